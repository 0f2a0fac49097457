"""Copy me: a co-simulation master in Python (fmpy's FMU2Slave and FMU3Slave) that steps an SSP 1.0
system exactly like drape does (docs/orchestrator.md), and writes the same columns to a CSV.
Components may be FMI 2.0 or FMI 3.0 Co-Simulation FMUs, in any mix (systems/auv_survey_fmi3.ssd,
systems/auv_survey_mixed.ssd).

    .venv/bin/python tests/examples/fmpy_master.py systems/auv_survey.ssd out.csv \
        [--stop-time 300] [--jacobi] [--set planner.mode=smoothed] [--fmu-dir target/fmus]

Semantics reproduced (independently of drape's code, from its documentation):

* time is a tick count k, t_k = start + k*h, computed as (k * m) / 10**e when h = m / 10**e
  has a short decimal form (t_3 = 0.3), never accumulated;
* stepping order: a topological order of the connections that are not delayed
  (annotation ``com.drape.delay``), ties broken by declaration order;
* initialization: fmi2SetupExperiment(start, stop) on every FMI 2.0 component (declaration
  order), then one component at a time in stepping order: system-file parameter bindings and
  overrides, EnterInitializationMode (FMI 3.0: with start and stop), the connected inputs whose
  source is already initialized, ExitInitializationMode, read the outputs; the t_0 row is that
  state;
* Gauss-Seidel tick k: snapshot the sources of the delayed connections, then for each
  component in order: set all its connected inputs (delayed ones from the snapshot, the
  others from the source's latest outputs), fmi2DoStep(t_k, h), read all its outputs;
* Jacobi tick k: every component gets the outputs of the end of tick k-1, then all step;
* one row per tick with every output of every component (model order), Integer and Boolean
  as numbers.

FMI 3.0 components are addressed by their own value references (read from their
modelDescription.xml; they differ from FMI 2.0's) and types: Float64, Int32, Enumeration as
Int64, Boolean, String.

Only what the AUV system uses is supported: one level of components, no decimation
(osp:StepSizeHint is refused), no system-level connectors, inline parameter sets.
"""
import argparse
import csv
import pathlib
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from decimal import Decimal

import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
DELAY = "com.drape.delay"


class SystemFile:
    """What the master needs from an .ssd: components, connections, bindings, timing."""

    def __init__(self, path, fmu_dirs=()):
        self.path = pathlib.Path(path)
        root = ET.parse(self.path).getroot()
        system = root.find("ssd:System", NS)
        if system.find("ssd:Connectors", NS) is not None:
            raise ValueError("system-level connectors are not supported")
        self.components = []  # (name, fmu path)
        self.bindings = {}  # component -> [(parameter name, ssv type, value text)]
        for c in system.findall("ssd:Elements/ssd:Component", NS):
            name = c.get("name")
            if c.find(".//osp:StepSizeHint", NS) is not None:
                raise ValueError(f"{name}: decimation (osp:StepSizeHint) is not supported here")
            self.components.append((name, self._resolve(c.get("source"), fmu_dirs)))
            params = []
            for p in c.findall("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                               "ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
                (value,) = list(p)
                params.append((p.get("name"), value.tag.split("}")[1], value.get("value")))
            self.bindings[name] = params
        self.connections = []  # (from comp, from var, to comp, to var, delayed)
        for c in system.findall("ssd:Connections/ssd:Connection", NS):
            delayed = any(a.get("type") == DELAY
                          for a in c.findall("ssd:Annotations/ssc:Annotation", NS))
            self.connections.append((c.get("startElement"), c.get("startConnector"),
                                     c.get("endElement"), c.get("endConnector"), delayed))
        de = root.find("ssd:DefaultExperiment", NS)
        self.start = float(de.get("startTime", "0")) if de is not None else 0.0
        self.stop = float(de.get("stopTime")) if de is not None and de.get("stopTime") else None
        fixed = root.find(".//osp:FixedStepAlgorithm", NS)
        self.step = float(fixed.get("baseStepSize")) if fixed is not None else 0.1

    def _resolve(self, source, fmu_dirs):
        p = self.path.parent / source
        if p.exists():
            return p
        src = pathlib.PurePosixPath(source)
        # An FMI 3.0 build (fmi3/<Id>.fmu) must not fall back to the FMI 2.0 FMU of the same name.
        tail = pathlib.Path(src.parent.name, src.name) if src.parent.name == "fmi3" else src.name
        for d in fmu_dirs:
            q = pathlib.Path(d) / tail
            if q.exists():
                return q
        raise FileNotFoundError(f"{source} (relative to {self.path}) not found")

    def order(self):
        """Topological order of the non-delayed connections, ties by declaration order."""
        names = [n for n, _ in self.components]
        preds = {n: set() for n in names}
        for a, _, b, _, delayed in self.connections:
            if not delayed:
                preds[b].add(a)
        done, order = set(), []
        while len(order) < len(names):
            ready = [n for n in names if n not in done and preds[n] <= done]
            if not ready:
                raise ValueError(f"algebraic loop among {sorted(set(names) - done)}")
            order.append(ready[0])
            done.add(ready[0])
        return order


class Clock:
    """t_k = start + k*h without drift, as drape's Clock (docs/orchestrator.md, Time)."""

    def __init__(self, start, step):
        self.start, self.step = start, step
        sign, digits, exp = Decimal(repr(step)).normalize().as_tuple()
        mant = int("".join(map(str, digits)))
        self.decimal = (mant, -exp) if sign == 0 and 0 <= -exp <= 22 and mant < 2**20 else None

    def span(self, k):
        """The length of k base steps."""
        if self.decimal and k * self.decimal[0] < 2**53:
            m, e = self.decimal
            return float(k * m) / float(10**e)
        return k * self.step

    def time(self, k):
        return self.start + self.span(k)


# Per FMI version: variable type -> (fmpy setter, fmpy getter, conversion of a value to set).
ACCESS = {
    "2.0": {"Real": ("setReal", "getReal", float), "Integer": ("setInteger", "getInteger", int),
            "Enumeration": ("setInteger", "getInteger", int),
            "Boolean": ("setBoolean", "getBoolean", bool), "String": ("setString", None, str)},
    "3.0": {"Float64": ("setFloat64", "getFloat64", float), "Int32": ("setInt32", "getInt32", int),
            "Int64": ("setInt64", "getInt64", int), "Enumeration": ("setInt64", "getInt64", int),
            "Boolean": ("setBoolean", "getBoolean", bool), "String": ("setString", None, str)},
}
REAL = ("Real", "Float64")
INTEGER = ("Integer", "Int32", "Int64")


class Component:
    def __init__(self, name, fmu_path, workdir):
        self.name = name
        self.md = fmpy.read_model_description(str(fmu_path))
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        self.access = ACCESS["3.0" if self.fmi3 else "2.0"]
        unzip = fmpy.extract(str(fmu_path), unzipdir=str(pathlib.Path(workdir) / name))
        ident = self.md.coSimulation.modelIdentifier
        if self.fmi3:
            self.fmu = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=unzip,
                                 modelIdentifier=ident, instanceName=name)
        else:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                                 modelIdentifier=ident, instanceName=name)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.values = {v.name: 0.0 for v in self.outputs}
        self.inputs = []  # (input var name, source component, source var, delayed)
        self.initialized = False

    def _accessor(self, ty):
        if ty not in self.access:
            raise ValueError(f"{self.name}: variables of type {ty} are not supported")
        return self.access[ty]

    def setup_experiment(self, start, stop):
        if not self.fmi3:  # FMI 3.0 takes them in enterInitializationMode
            self.fmu.setupExperiment(tolerance=None, startTime=start, stopTime=stop)

    def enter_initialization_mode(self, start, stop):
        if self.fmi3:
            self.fmu.enterInitializationMode(tolerance=None, startTime=start, stopTime=stop)
        else:
            self.fmu.enterInitializationMode()

    def do_step(self, t, h):
        # FMI 3.0's doStep returns (eventHandlingNeeded, terminate, earlyReturn, lastTime):
        # none can happen without Event Mode and early return, which are not requested.
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def set(self, pairs):
        """Set (name, value) pairs, one call per FMI type (as drape batches them)."""
        by_type = {}
        for name, value in pairs:
            v = self.vars[name]
            by_type.setdefault(v.type, ([], []))
            by_type[v.type][0].append(v.valueReference)
            by_type[v.type][1].append(value)
        for ty, (vrs, vals) in by_type.items():
            setter, _, conv = self._accessor(ty)
            getattr(self.fmu, setter)(vrs, [conv(x) for x in vals])

    def read_outputs(self):
        by_type = {}
        for v in self.outputs:
            by_type.setdefault(v.type, []).append(v)
        for ty, vs in by_type.items():
            _, getter, _ = self._accessor(ty)
            if getter is None:
                raise ValueError(f"{self.name}: String outputs are not recorded")
            got = getattr(self.fmu, getter)([v.valueReference for v in vs])
            if ty == "Boolean":
                got = [int(b) for b in got]
            for v, x in zip(vs, got):
                self.values[v.name] = x

    def parse(self, name, text):
        """A parameter value given as text (enumerations by item name or number)."""
        v = self.vars[name]
        if v.type in REAL:
            return float(text)
        if v.type in INTEGER:
            return int(text)
        if v.type == "Enumeration":
            for item in v.declaredType.items:
                if item.name == text:
                    return int(item.value)
            return int(text)
        if v.type == "Boolean":
            return {"true": True, "1": True, "false": False, "0": False}[text.lower()]
        return text


def run(ssd, stop_time=None, overrides=(), jacobi=False, fmu_dirs=(), step_sizes="exact"):
    """Runs the system; returns (column names, rows) with rows[k] = [t_k, outputs...].

    step_sizes="exact" passes h to every DoStep (drape); "difference" passes
    t_k+1 - t_k in double precision (what libcosim does, e.g. 0.10000000000000003 at t_2).
    """
    system = SystemFile(ssd, fmu_dirs)
    stop = stop_time if stop_time is not None else system.stop
    clock = Clock(system.start, system.step)
    ticks = round((stop - system.start) / system.step)
    if abs(clock.time(ticks) - stop) > 1e-9 * max(1.0, abs(stop)):
        raise ValueError(f"stop time {stop} is not on the {system.step} s grid")
    workdir = tempfile.mkdtemp(prefix="fmpy_master_")
    try:
        comps = {n: Component(n, p, workdir) for n, p in system.components}
        for a, av, b, bv, delayed in system.connections:
            comps[b].inputs.append((bv, a, av, delayed))
        values = {n: [] for n in comps}
        for n, text in (o.split("=", 1) for o in overrides):
            cname, var = n.split(".", 1)
            values[cname].append((var, text))
        order = [comps[n] for n in system.order()]
        declared = [comps[n] for n, _ in system.components]
        names = ["time"] + [f"{c.name}.{v.name}" for c in declared for v in c.outputs]

        def row(k):
            return [clock.time(k)] + [c.values[v.name] for c in declared for v in c.outputs]

        for c in declared:
            c.fmu.instantiate(visible=False, loggingOn=False)
        for c in declared:
            c.setup_experiment(system.start, stop)
        for c in order:
            params = {}
            for name, _, text in system.bindings[c.name]:
                params[name] = c.parse(name, text)
            for name, text in values[c.name]:
                params[name] = c.parse(name, text)
            c.set(params.items())
            c.enter_initialization_mode(system.start, stop)
            c.set([(iv, comps[src].values[sv]) for iv, src, sv, _ in c.inputs
                   if comps[src].initialized])
            c.fmu.exitInitializationMode()
            c.read_outputs()
            c.initialized = True
        rows = [row(0)]
        h = clock.span(1)
        for k in range(ticks):
            t = clock.time(k)
            if step_sizes == "difference":
                h = clock.time(k + 1) - t
            if jacobi:
                frozen = {c.name: [(iv, comps[src].values[sv]) for iv, src, sv, _ in c.inputs]
                          for c in order}
                for c in order:
                    c.set(frozen[c.name])
                    c.do_step(t, h)
                for c in order:
                    c.read_outputs()
            else:
                snapshot = {(src, sv): comps[src].values[sv]
                            for c in order for _, src, sv, d in c.inputs if d}
                for c in order:
                    c.set([(iv, snapshot[(src, sv)] if d else comps[src].values[sv])
                           for iv, src, sv, d in c.inputs])
                    c.do_step(t, h)
                    c.read_outputs()
            rows.append(row(k + 1))
        for c in declared:
            c.fmu.terminate()
            c.fmu.freeInstance()
        return names, rows
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


def write_csv(path, names, rows):
    """Shortest round-trip floats (repr), like drape's CSV."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in rows:
            w.writerow([repr(float(x)) for x in r])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ssd")
    ap.add_argument("out")
    ap.add_argument("--stop-time", type=float)
    ap.add_argument("--jacobi", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE")
    ap.add_argument("--fmu-dir", action="append", default=["target/fmus"])
    ap.add_argument("--step-sizes", choices=["exact", "difference"], default="exact")
    a = ap.parse_args(argv)
    names, rows = run(a.ssd, a.stop_time, a.set, a.jacobi, a.fmu_dir, a.step_sizes)
    write_csv(a.out, names, rows)
    print(f"wrote {a.out}: {len(rows)} rows, {len(names) - 1} outputs")


if __name__ == "__main__":
    sys.exit(main())
