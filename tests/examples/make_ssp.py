"""Copy me: pack an SSD and its FMUs into one .ssp archive for other SSP tools.

    .venv/bin/python tests/examples/make_ssp.py systems/auv_survey.ssd auv_survey.ssp
    .venv/bin/python tests/examples/make_ssp.py systems/auv_survey.ssd auv_survey_libcosim.ssp --libcosim

The archive holds SystemStructure.ssd and resources/<name>.fmu; every component's `source`
is rewritten to resources/<file name>, nothing else changes. FMUs are taken from the path
in `source` (relative to the .ssd) or, when that does not exist, from --fmu-dir.

--libcosim also removes what libcosim 0.11.2 (libcosimpy 0.0.6) cannot take: connectors
declared <ssc:Enumeration> and parameter bindings with <ssv:Enumeration> values (it aborts
on both), i.e. the planner's `mode` connector and binding in the shipped system. libcosim
ignores FMI 2.0 Enumeration variables anyway, so the Planner then runs its start value
(mode = smoothed).
"""
import argparse
import pathlib
import re
import sys
import zipfile

SOURCE = re.compile(r'(<ssd:Component\b[^>]*\bsource=")([^"]+)(")')


def libcosim_compatible(ssd_text):
    text = re.sub(r'\s*<ssd:Connector\b[^>]*>\s*<ssc:Enumeration\b[^>]*/>\s*</ssd:Connector>', "",
                  ssd_text)
    bindings = re.compile(r"\s*<ssd:ParameterBindings>.*?</ssd:ParameterBindings>", re.S)
    return bindings.sub(lambda m: "" if "<ssv:Enumeration" in m.group(0) else m.group(0), text)


def pack(ssd, out, fmu_dirs=("target/fmus",), libcosim=False):
    ssd = pathlib.Path(ssd)
    text = ssd.read_text()
    if libcosim:
        text = libcosim_compatible(text)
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
    ap.add_argument("--libcosim", action="store_true")
    ap.add_argument("--fmu-dir", action="append", default=["target/fmus"])
    a = ap.parse_args(argv)
    out = pack(a.ssd, a.out, a.fmu_dir, a.libcosim)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(main())
