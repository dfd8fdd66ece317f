"""Reports for people: Markdown, PNG figures and a JSON summary, written safely.

What it offers:

- :func:`write_reports` (``build``): run every analysis on a robot and write ``README.md``,
  ``model.md``, ``open_loop.md``, ``switching.md``, ``perturbation.md``, ``stability.md``,
  ``certificates.md``, ``closed_loop.md``, ``design.md``, the figures and ``summary.json``
  (the ``omni-analysis report`` command); ``skip=`` leaves out any of
  :data:`OPTIONAL_SECTIONS`;
- one renderer per report (``model_md``, ``open_loop_md``, ``switching_md``,
  ``perturbation_md``, ``stability_md``, ``certificates_md``, ``closed_loop_md``,
  ``design_md``), each a function of analysis results to Markdown;
- :func:`write_identification_report` (``identification_md``): ``identification.md`` and its
  figures (the ``omni-analysis identify --report`` command);
- :func:`markdown_table` (``tables``): the one table helper of every report;
- ``summary.json``'s schema, validator and strict-JSON conversion (``summary``);
- the safe writer (``safe_output``): never overwrites a user's file, stages inside the
  output folder, moves files into place atomically, cleans up after any failure.
"""

from .build import write_reports as write_reports
from .closed_loop_md import closed_loop_report as closed_loop_report
from .identification_md import write_identification_report as write_identification_report
from .model_md import model_report as model_report
from .open_loop_md import open_loop_report as open_loop_report
from .perturbation_md import perturbation_report as perturbation_report
from .safe_output import MANIFEST as MANIFEST
from .safe_output import OutputWriteError as OutputWriteError
from .safe_output import ReportFolder as ReportFolder
from .safe_output import UnsafeOutputError as UnsafeOutputError
from .safe_output import write_text_atomic as write_text_atomic
from .sections import OPTIONAL_SECTIONS as OPTIONAL_SECTIONS
from .sections import SECTIONS as SECTIONS
from .sections import report_files as report_files
from .stability_json import stability_summary as stability_summary
from .stability_md import stability_report as stability_report
from .summary import SUMMARY_SCHEMA as SUMMARY_SCHEMA
from .summary import strict_json as strict_json
from .summary import validate_summary as validate_summary
from .switching_md import switching_report as switching_report
from .tables import markdown_table as markdown_table

__all__ = [
    "MANIFEST",
    "OPTIONAL_SECTIONS",
    "SECTIONS",
    "SUMMARY_SCHEMA",
    "OutputWriteError",
    "ReportFolder",
    "UnsafeOutputError",
    "closed_loop_report",
    "markdown_table",
    "model_report",
    "open_loop_report",
    "perturbation_report",
    "report_files",
    "stability_report",
    "stability_summary",
    "strict_json",
    "switching_report",
    "validate_summary",
    "write_identification_report",
    "write_reports",
    "write_text_atomic",
]
