"""Result objects print short: scalars in full, arrays as shapes, nested results as names."""

import numpy as np

from omni_analysis import RobotParameters
from omni_analysis.certify import contraction_certificate


def test_results_print_in_a_few_lines(paper_studies, paper_certificates):
    from omni_analysis.studies import switching_study

    cert = contraction_certificate(RobotParameters.paper())
    for result in (
        paper_studies[1],
        switching_study(paper_studies[1]),
        cert,
        paper_certificates,
    ):
        text = repr(result)
        assert len(text) <= 300 and "\n" not in text, text
        assert text.startswith(type(result).__name__ + "(")
    assert "P=<array 3x3>" in repr(cert)
    assert f"decay_rate={cert.decay_rate:.6g}" in repr(cert)
    assert "array(" not in repr(paper_studies[1])  # no array printed in full
    assert np.isfinite(cert.decay_rate)
