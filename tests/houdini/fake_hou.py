"""A stand-in for Houdini's `hou` module: only the calls houdini_examples/*.py make, with the
signatures of the Houdini 20 docs, so those scripts run here. It checks our use of the buffers
(types, shapes, attribute kinds, int storage) and, for the ROP/TOP builders, the node types and
internal parameter names they set (NODE_PARMS: an unknown name gives None, as node.parm() does in
Houdini); it proves nothing about Houdini itself.
"""
import enum
import re

import numpy as np


class attribType(enum.Enum):  # noqa: N801 (hou's names)
    Point = 1
    Global = 2


class attribData(enum.Enum):  # noqa: N801
    Float = 1
    Int = 2
    String = 3


class numericData(enum.Enum):  # noqa: N801
    Int32 = np.int32
    Int64 = np.int64
    Float32 = np.float32
    Float64 = np.float64


class NodeError(Exception):
    pass


class OperationFailed(Exception):
    pass


class OperationInterrupted(Exception):
    pass


class InterruptableOperation:
    """`with hou.InterruptableOperation(name, open_interrupt_dialog=True) as op:` then
    op.updateProgress(fraction) raises OperationInterrupted once the user pressed Esc (here: once
    INTERRUPT_AFTER updates were made; None: never)."""
    INTERRUPT_AFTER = None
    updates = []

    def __init__(self, operation_name, long_operation_name=None, open_interrupt_dialog=False):
        self.name = operation_name

    def __enter__(self):
        InterruptableOperation.updates = []
        return self

    def __exit__(self, *exc):
        return False

    def updateProgress(self, percentage=-1.0):  # noqa: N802
        assert percentage == -1.0 or 0.0 <= percentage <= 1.0, f"progress {percentage} outside [0, 1]"
        InterruptableOperation.updates.append(percentage)
        if self.INTERRUPT_AFTER is not None and len(self.updates) > self.INTERRUPT_AFTER:
            raise OperationInterrupted("interrupted by the user")


# The storage hou.Geometry.addAttrib gives an int attribute (it has no storage argument; which one
# Houdini picks is not documented where we looked): the tests run with both, 32-bit and 64-bit.
INT_STORAGE = numericData.Int32


class Attrib:
    def __init__(self, name, data, size, storage=None):
        self._name, self._data, self._size = name, data, size
        self._storage = storage or (INT_STORAGE if data == attribData.Int else numericData.Float32)

    def dataType(self):  # noqa: N802
        return self._data

    def numericDataType(self):  # noqa: N802
        return self._storage

    def size(self):
        return self._size


class Geometry:
    def __init__(self):
        self.clear()

    def clear(self):
        self.n = 0
        self.polygons = []  # point-number tuples, as createPolygons got them
        self.attribs = {"P": (attribData.Float, 3, np.zeros((0, 3)))}
        self.storage = {"P": numericData.Float32}
        self.globals = {}

    def points(self):
        return list(range(self.n))

    def findPointAttrib(self, name):  # noqa: N802
        a = self.attribs.get(name)
        return None if a is None else Attrib(name, a[0], a[1], self.storage[name])

    def _values(self, name):
        if name not in self.attribs:
            raise KeyError(f"no point attribute {name}")
        return self.attribs[name]

    def pointFloatAttribValuesAsString(self, name, float_type=numericData.Float32):  # noqa: N802
        data, size, values = self._values(name)
        assert data == attribData.Float
        return np.asarray(values, dtype=float_type.value).tobytes()

    def pointIntAttribValuesAsString(self, name, int_type=numericData.Int32):  # noqa: N802
        data, size, values = self._values(name)
        assert data == attribData.Int
        return np.asarray(values, dtype=int_type.value).tobytes()

    def createPoints(self, positions):  # noqa: N802
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        old = self.n
        self.n += len(positions)
        for name, (data, size, values) in list(self.attribs.items()):
            default = positions if name == "P" else np.zeros((len(positions), size) if size > 1 else len(positions))
            self.attribs[name] = (data, size, np.concatenate([np.asarray(values)[:old], default]))

    def createPolygons(self, points, is_closed=True):  # noqa: N802
        """points: a sequence of sequences of point numbers (Houdini 19+ also takes hou.Point)."""
        polygons = [tuple(int(i) for i in poly) for poly in points]
        assert all(0 <= i < self.n for poly in polygons for i in poly), "point number out of range"
        assert is_closed
        self.polygons.extend(polygons)
        return polygons

    def addAttrib(self, kind, name, default):  # noqa: N802
        if kind == attribType.Global:
            self.globals[name] = default
            return
        size = len(default) if isinstance(default, tuple) else 1
        data = attribData.Int if isinstance(default, int) else attribData.Float
        shape = (self.n, size) if size > 1 else (self.n,)
        self.attribs[name] = (data, size, np.full(shape, default, dtype=np.float64))
        self.storage[name] = INT_STORAGE if data == attribData.Int else numericData.Float32
        return self.findPointAttrib(name)

    def _set(self, name, raw, dtype, data):
        kind, size, _ = self._values(name)
        assert kind == data, f"{name}: wrong attribute type"
        values = np.frombuffer(raw, dtype=dtype)
        assert values.size == self.n * size, f"{name}: {values.size} values for {self.n} points x {size}"
        values = values.astype(self.storage[name].value)   # kept at the attribute's precision
        self.attribs[name] = (kind, size, values.reshape(-1, size) if size > 1 else values)

    def setPointFloatAttribValuesFromString(self, name, raw, float_type=numericData.Float32):  # noqa: N802
        self._set(name, raw, float_type.value, attribData.Float)

    def setPointIntAttribValuesFromString(self, name, raw, int_type=numericData.Int32):  # noqa: N802
        self._set(name, raw, int_type.value, attribData.Int)

    def loadFromFile(self, path):  # noqa: N802
        with open(path, "rb") as f:               # Houdini would parse it; we only note the file
            self.globals.setdefault("loaded", []).append((path, len(f.read())))

    def merge(self, other):
        self.globals.setdefault("loaded", []).extend(other.globals.get("loaded", []))


_state = {"fps": 24.0, "frame": 1, "hip": "/tmp/fake_hip"}


def fps():
    return _state["fps"]


def frameToTime(frame):  # noqa: N802
    return (frame - 1) / _state["fps"]


class hipFile:  # noqa: N801
    @staticmethod
    def basename():
        return "shot010.hip"


def intFrame():  # noqa: N802
    return int(_state["frame"])


def setFrame(frame):  # noqa: N802
    _state["frame"] = frame


class text:  # noqa: N801
    @staticmethod
    def expandStringAtFrame(s, frame):  # noqa: N802
        """$HIP, $F and $F<n> (what our patterns use); ####, %04d are left alone, as in Houdini."""
        s = s.replace("$HIP", _state["hip"])
        return re.sub(r"\$F(\d)?(?![A-Za-z0-9_])", lambda m: str(int(frame)).zfill(int(m.group(1) or 1)), s)


# Internal parameter names (default values) of the node types the builders create; tuples are
# name -> component names. Menus: name -> labels (index = the value).
NODE_PARMS = {
    "shell": {"command": "", "shellexec": 1, "trange": 0, "f1": 1, "f2": 240, "f3": 1,
              "prerender": "", "lprerender": "hscript", "preframe": "", "lpreframe": "hscript",
              "postframe": "", "lpostframe": "hscript", "postrender": "", "lpostrender": "hscript"},
    "ropfetch": {"roppath": "", "framegeneration": 0, "range1": 1, "range2": 1, "range3": 1,
                 "framesperbatch": 1, "batchall": 0},
    "genericgenerator": {"itemcount": 1, "pdg_command": "", "shellcommand": 0},
    "topnet": {},
    "ropnet": {},
    "obj": {},
    "sop": {},
}
PARM_TUPLES = {"f": ("f1", "f2", "f3"), "range": ("range1", "range2", "range3")}
# ROP Fetch "Evaluate Using" (framegeneration): the labels our sources name, at their indices
# (index 2 is not named by them and is left out of the match).
MENUS = {"framegeneration": ("Single Frame", "Frame Range", "(not modelled)", "ROP Node Configuration")}


class Parm:
    def __init__(self, node, name):
        self._node, self._name = node, name

    def name(self):
        return self._name

    def set(self, value):
        if self._name in MENUS and not (isinstance(value, int) and 0 <= value < len(MENUS[self._name])):
            raise TypeError(f"{self._name}: menu index expected, got {value!r}")
        self._node.values[self._name] = value

    def eval(self):
        return self._node.values[self._name]

    def menuLabels(self):  # noqa: N802
        return MENUS.get(self._name, ())

    def deleteAllKeyframes(self):  # noqa: N802
        pass


class ParmTuple:
    def __init__(self, node, names):
        self._parms = [Parm(node, n) for n in names]

    def set(self, values):
        assert len(values) == len(self._parms), "wrong tuple size"
        for p, v in zip(self._parms, values):
            p.set(v)

    def eval(self):
        return tuple(p.eval() for p in self._parms)

    def deleteAllKeyframes(self):  # noqa: N802
        pass


class ParmTemplate:
    """hou.FloatParmTemplate / IntParmTemplate / StringParmTemplate: name, label, components,
    default_value (a tuple), and the keyword arguments the SOP builder passes."""
    ALLOWED = {"min", "max", "min_is_strict", "max_is_strict", "menu_items", "menu_labels", "help"}

    def __init__(self, name, label, num_components, default_value=(), **kwargs):
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name), f"invalid parameter name {name!r}"
        assert num_components == 1 and len(default_value) == 1, "one component, one default"
        unknown = set(kwargs) - self.ALLOWED
        assert not unknown, f"unknown keyword arguments {unknown}"
        self._name, self._label, self._default, self.kwargs, self._help = name, label, default_value, kwargs, ""

    def name(self):
        return self._name

    def label(self):
        return self._label

    def defaultValue(self):  # noqa: N802
        return self._default

    def setHelp(self, text):  # noqa: N802
        self._help = text

    def help(self):
        return self._help


class FloatParmTemplate(ParmTemplate):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        assert all(isinstance(v, float) for v in self._default)


class IntParmTemplate(ParmTemplate):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        assert all(isinstance(v, int) for v in self._default)


class StringParmTemplate(ParmTemplate):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        assert all(isinstance(v, str) for v in self._default)
        items = kwargs.get("menu_items", ())
        assert not items or self._default[0] in items, "default not among the menu items"


class ParmTemplateGroup:
    def __init__(self, templates=()):
        self._entries = list(templates)

    def entries(self):
        return tuple(self._entries)

    def find(self, name):
        return next((t for t in self._entries if t.name() == name), None)

    def append(self, template):
        assert self.find(template.name()) is None, f"parameter {template.name()} already there"
        self._entries.append(template)


class NodeType:
    def __init__(self, name):
        self._name = name

    def name(self):
        return self._name


class Node:
    def __init__(self, path, type_name, geo=None):
        if type_name not in NODE_PARMS:
            raise OperationFailed(f"Invalid node type name {type_name}")
        self._path, self._type = path, type_name
        self.values = dict(NODE_PARMS[type_name])
        self.inputs, self.display = [], False
        self._geo = geo
        _nodes[path] = self

    def path(self):
        return self._path

    def type(self):
        return NodeType(self._type)

    def geometry(self):
        return self._geo

    def node(self, name):
        return _nodes.get(name if name.startswith("/") else f"{self._path.rstrip('/')}/{name}")

    def createNode(self, type_name, name):  # noqa: N802
        return Node(f"{self._path.rstrip('/')}/{name}", type_name)

    def parm(self, name):
        return Parm(self, name) if name in self.values else None

    def parmTuple(self, name):  # noqa: N802
        names = PARM_TUPLES.get(name)
        return ParmTuple(self, names) if names and all(n in self.values for n in names) else None

    def evalParm(self, name):  # noqa: N802
        return self.values[name]

    def parmTemplateGroup(self):  # noqa: N802
        return ParmTemplateGroup(getattr(self, "_templates", ()))

    def setParmTemplateGroup(self, group):  # noqa: N802
        """New parameters take their defaults; existing ones keep their values."""
        self._templates = group.entries()
        for t in self._templates:
            self.values.setdefault(t.name(), t.defaultValue()[0])

    def setInput(self, index, node):  # noqa: N802
        self.inputs[index:index + 1] = [node]

    def setDisplayFlag(self, on):  # noqa: N802
        self.display = on

    def moveToGoodPosition(self):  # noqa: N802
        pass

    def render_frame(self, frame, log):
        """A Shell ROP rendering one frame: its inputs first, then Pre-Frame script, then command
        (the command is only recorded: nothing is run)."""
        for n in self.inputs:
            n.render_frame(frame, log)
        setFrame(frame)
        if self.values.get("preframe") and self.values.get("lpreframe") == "python":
            exec(self.values["preframe"], {})
        if self.values.get("command"):
            log.append((self._path, frame, text.expandStringAtFrame(self.values["command"], frame)))

    def render(self):
        """The frames of the ROP's range (trange 1: f1..f2 by f3; 0: the current frame only)."""
        log = []
        if self.values["trange"] == 1:
            frames = range(self.values["f1"], self.values["f2"] + 1, self.values["f3"])
        else:
            frames = [intFrame()]
        for f in frames:
            self.render_frame(f, log)
        return log


_nodes = {}


def reset(hip="/tmp/fake_hip"):
    """A new scene: /out and /obj, nothing else."""
    _nodes.clear()
    _state.update(frame=1, hip=hip)
    Node("/out", "ropnet")
    Node("/obj", "obj")


def add_sop(path, geo):
    return Node(path, "sop", geo)


def node(path):
    return _nodes.get(path)


reset()
