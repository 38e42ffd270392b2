"""The full-knowledge oracle, for scoring only: a short closed tour from home whose scans see 99 % of a
scene's feasible space, computed from the ground truth. Missions are measured against it
(`path_over_oracle`, `time_over_oracle`); nothing the drone decides may import this package.
See docs/oracle.md for what it assumes and costs."""

from explorer.oracle.oracle import OracleParams, OracleTour, compute_oracle, coverage_target, remember_oracle

__all__ = ["OracleParams", "OracleTour", "compute_oracle", "coverage_target", "remember_oracle"]
