"""Tests of obscert.export.json_document: bit-exact round trip, refusal of edited or foreign documents."""

from __future__ import annotations

import json

import numpy as np
import pytest

import obscert as oc
from obscert.export.gain import export_gain
from obscert.export.json_document import load_exported_json
from obscert.export.rounding import ExportError
from obscert.models import sins16

NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))


@pytest.fixture(scope="module")
def sins_cert():
    return oc.certify_detectability(sins16(**NEGATIVE))


def _bits(a, dtype):
    return np.ascontiguousarray(a, dtype=dtype).view(np.uint32 if dtype == "float32" else np.uint64)


# ----------------------------------------------------------------------------- JSON
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_json_round_trip_is_bit_exact(sins_cert, dtype, tmp_path):
    path = tmp_path / "gain.json"
    text = export_gain(sins_cert, fmt="json", dtype=dtype, path=path, problem="sins16-negative")
    assert path.read_text(encoding="utf-8") == text
    doc = load_exported_json(text)
    expected = np.asarray(sins_cert.L).astype(dtype)
    assert doc["L"].dtype == np.dtype(dtype)
    assert np.array_equal(_bits(doc["L"], dtype), _bits(expected, dtype))
    assert np.array_equal(_bits(doc["P"], "float64"), _bits(sins_cert.P, "float64"))
    sys = sins_cert.system
    assert (doc["n"], doc["p"], doc["dt"]) == (16, 6, None)
    assert doc["state_names"] == list(sys.state_names)
    assert doc["output_names"] == list(sys.output_names)
    prov = doc["provenance"]
    assert prov["system_fingerprint"] == sys.fingerprint()
    assert prov["problem"] == "sins16-negative" and prov["obscert_version"] == oc.__version__
    assert prov["certified_decay_rate"] == sins_cert.decay_rate
    assert doc["rounding_check"]["ok_after"] and not doc["forced"]


def test_json_rejects_edited_decimal_and_foreign_documents(sins_cert):
    doc = json.loads(export_gain(sins_cert))
    doc["L"]["decimal"][0][0] = "0.5"
    with pytest.raises(ExportError, match="decimal and hex"):
        load_exported_json(json.dumps(doc))
    with pytest.raises(ExportError, match="not an obscert gain export"):
        load_exported_json(sins_cert.to_json())
    with pytest.raises(ExportError, match="not JSON"):
        load_exported_json("{")
