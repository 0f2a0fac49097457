"""Copy me: pack an SSD and its FMUs into one .ssp archive for other SSP tools.

    .venv/bin/python tests/examples/make_ssp.py systems/auv_survey.ssd auv_survey.ssp

The archive holds SystemStructure.ssd and resources/<name>.fmu; every component's `source`
is rewritten to resources/<file name>, nothing else changes. FMUs are taken from the path
in `source` (relative to the .ssd) or, when that does not exist, from --fmu-dir.

The archive of the shipped system runs as it is in fmpy.ssp and libcosim (both tested; it
declares no Enumeration connector or binding, which libcosim 0.11.2 aborts on).
"""
import argparse
import pathlib
import re
import sys
import zipfile

SOURCE = re.compile(r'(<ssd:Component\b[^>]*\bsource=")([^"]+)(")')


def pack(ssd, out, fmu_dirs=("target/fmus",)):
    ssd = pathlib.Path(ssd)
    text = ssd.read_text()
    fmus = {}

    def rewrite(m):
        source = m.group(2)
        path = ssd.parent / source
        if not path.exists():
            path = next((pathlib.Path(d) / pathlib.PurePosixPath(source).name for d in fmu_dirs
                         if (pathlib.Path(d) / pathlib.PurePosixPath(source).name).exists()), path)
        if not path.exists():
            raise FileNotFoundError(f"{source} (relative to {ssd}) not found")
        name = f"resources/{path.name}"
        fmus[name] = path
        return m.group(1) + name + m.group(3)

    text = SOURCE.sub(rewrite, text)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", text)
        for name, path in fmus.items():
            z.write(path, name)
    return pathlib.Path(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ssd")
    ap.add_argument("out")
    ap.add_argument("--fmu-dir", action="append", default=["target/fmus"])
    a = ap.parse_args(argv)
    out = pack(a.ssd, a.out, a.fmu_dir)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(main())
