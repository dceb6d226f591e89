"""Studies as data: a study file (studies/*.yaml) declares runs on the compare and sweep
engines, the metrics read and the claims judged; ``nh-mj study`` runs it into study.json
(every number, with its provenance) and renders study.md from that JSON alone.

:mod:`~nh_mj.studies.spec` validates the file, :mod:`~nh_mj.studies.engine` runs it,
:mod:`~nh_mj.studies.claims` judges the claims, :mod:`~nh_mj.studies.render` writes and
checks the page, :mod:`~nh_mj.studies.template` fills the prose's placeholders.
docs/studies.md describes the format.
"""
