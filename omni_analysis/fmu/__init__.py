"""The robot as an FMU, for Simulink, OpenModelica or any FMI 2.0 co-simulation master.

:func:`export_fmu` (``omni-analysis fmu``) builds an FMI 2.0 co-simulation FMU with pythonfmu
(``pip install 'omni_analysis[fmu]'``); its model (:mod:`.slave`) advances
:class:`omni_analysis.Stepper` over each communication step. The importer runs it with a
Python that has ``omni_analysis`` installed.
"""

from .export import MODEL_IDENTIFIER as MODEL_IDENTIFIER
from .export import export_fmu as export_fmu

__all__ = ["MODEL_IDENTIFIER", "export_fmu"]
