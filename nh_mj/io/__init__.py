"""Files in and out: scenario schema, MCAP logs, Rerun conversion."""
