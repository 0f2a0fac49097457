"""Regenerate the committed interop reference CSV with our master (`drape run`).

    .venv/bin/python tests/reference/interop/regenerate.py

Run it after a change to an FMU or to the master that changes results on purpose;
tests/test_interop_reference.py::test_reference_csv_is_not_stale fails until you do.
Uses the FMUs in $DRAPE_FMU_DIR or target/fmus (`cargo xtask fmus`) and the drape binary
in $DRAPE_BIN or target/{release,debug}/drape.
"""
import sys

from common import REFERENCE_CSV, REFERENCE_SET, REFERENCE_STOP, ROOT, DrapeCsv, run_drape


def regenerate(out=REFERENCE_CSV):
    # run from the repository root with a relative system path: the header is then
    # the same on every clone
    run_drape("systems/auv_survey.ssd", out, REFERENCE_STOP, REFERENCE_SET, cwd=ROOT)
    ref = DrapeCsv(out)
    if not ref.status.startswith("# status: completed"):
        raise SystemExit(f"drape did not complete: {ref.status}")
    return ref


if __name__ == "__main__":
    ref = regenerate(sys.argv[1] if len(sys.argv) > 1 else REFERENCE_CSV)
    print(f"wrote {ref.path}: {len(ref.rows)} rows, {len(ref.names) - 1} outputs")
