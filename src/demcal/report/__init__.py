"""Calibration reports: one self-contained HTML page with plots, plus CSV/JSON of every number.

>>> from demcal.report import write_report  # write_report(calibrate(...), "folder/")
"""

from demcal.report.html import write_report

__all__ = ["write_report"]
