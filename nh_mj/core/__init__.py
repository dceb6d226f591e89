"""Pure math of the Fu et al. (2018) controller: no MuJoCo, no file formats."""
