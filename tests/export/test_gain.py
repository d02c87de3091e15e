"""export_gain: argument checks and refusals, and the names export re-exports.

The JSON form is tested in tests/export/test_json_document.py, the C header and the refusal
of a gain that rounding breaks in tests/export/test_c_header.py, the re-verification after
rounding in tests/export/test_rounding.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import obscert as oc
import obscert.export as export
from obscert.export.gain import export_gain
from obscert.export.rounding import ExportError
from obscert.models import single_channel_augmented, sins16

NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))


@pytest.fixture(scope="module")
def sins_cert():
    return oc.certify_detectability(sins16(**NEGATIVE))


def test_bad_requests_raise(sins_cert):
    refuted = oc.certify_detectability(single_channel_augmented(0.01, 0.01))
    with pytest.raises(ExportError, match="not 'detectable'"):
        export_gain(refuted)
    with pytest.raises(ExportError, match="fmt"):
        export_gain(sins_cert, fmt="yaml")
    with pytest.raises(ExportError, match="dtype"):
        export_gain(sins_cert, dtype="float16")
    with pytest.raises(ExportError, match="C identifier"):
        export_gain(sins_cert, fmt="c", name="1bad-name")
    with pytest.raises(ExportError, match="DetectabilityCertificate or an ObserverDesign"):
        export_gain(np.eye(2))
    assert issubclass(ExportError, oc.ObscertError) and issubclass(ExportError, ValueError)


def test_the_export_package_holds_the_names_of_its_modules():
    import obscert.export.json_document as export_json
    import obscert.export.rounding as export_rounding

    for name in ("ExportError", "RoundingCheck", "check_rounding", "DTYPES"):
        assert getattr(export, name) is getattr(export_rounding, name)
    for name in ("load_exported_json", "EXPORT_FORMAT", "EXPORT_VERSION"):
        assert getattr(export, name) is getattr(export_json, name)
