"""records: the verdict, the witness and the solver record, and their JSON forms."""

from __future__ import annotations

import json

import numpy as np

from obscert.certify.records import SolverRecord, Verdict, Witness


# ----------------------------------------------------------------------------- verdict type
def test_verdict_compares_with_plain_strings():
    assert Verdict.DETECTABLE == "detectable" and str(Verdict.NOT_DETECTABLE) == "not_detectable"
    assert Verdict("inconclusive") is Verdict.INCONCLUSIVE
    assert {v.value for v in Verdict} == {"detectable", "not_detectable", "inconclusive"}


# ----------------------------------------------------------------------------- parts
def test_witness_round_trip_by_itself(certs, same_bits):
    for key in ("not_detectable", "exact_witness"):
        w = certs[key].witness
        v = Witness.from_dict(json.loads(json.dumps(w.to_dict(), allow_nan=False)))
        assert v.eigenvalue == w.eigenvalue and v.rational == w.rational and v.exact == w.exact
        assert same_bits(v.vector, np.asarray(w.vector, complex))
        assert not v.vector.flags.writeable


def test_witness_complex_eigenvalue_and_signed_zero(same_bits):
    w = Witness(complex(-0.0, 2.5), np.array([1.0 + 0.5j, -0.0j]), 1e-17, 0.0, 2e-17)
    v = Witness.from_dict(json.loads(json.dumps(w.to_dict())))
    assert v.eigenvalue == w.eigenvalue and np.signbit(v.eigenvalue.real)
    assert same_bits(v.vector, w.vector) and v.dual is None and v.rational is None


def test_solver_record_round_trip_and_defaults():
    rec = SolverRecord("lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    back = SolverRecord.from_dict(json.loads(json.dumps(rec.to_dict())))
    assert (back.method, back.attempts, back.raw_status, back.seconds) == (
        "lmi", ("structure: failed", "lmi: verified"), "Solved", 0.25)
    bare = SolverRecord.from_dict({"method": "none"})
    assert (bare.attempts, bare.raw_status, bare.seconds) == ((), "", 0.0)
