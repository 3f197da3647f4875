"""A stand-in for Houdini's `hou` module: only the calls houdini_examples/hou_*.py make, with the
signatures of the Houdini 20 docs, so those scripts run here. It checks our use of the buffers
(types, shapes, attribute kinds); it proves nothing about Houdini itself.
"""
import enum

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


class Attrib:
    def __init__(self, name, data, size):
        self._name, self._data, self._size = name, data, size

    def dataType(self):  # noqa: N802
        return self._data

    def size(self):
        return self._size


class Geometry:
    def __init__(self):
        self.clear()

    def clear(self):
        self.n = 0
        self.attribs = {"P": (attribData.Float, 3, np.zeros((0, 3)))}
        self.globals = {}

    def points(self):
        return list(range(self.n))

    def findPointAttrib(self, name):  # noqa: N802
        a = self.attribs.get(name)
        return None if a is None else Attrib(name, a[0], a[1])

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

    def addAttrib(self, kind, name, default):  # noqa: N802
        if kind == attribType.Global:
            self.globals[name] = default
            return
        size = len(default) if isinstance(default, tuple) else 1
        data = attribData.Int if isinstance(default, int) else attribData.Float
        shape = (self.n, size) if size > 1 else (self.n,)
        self.attribs[name] = (data, size, np.full(shape, default, dtype=np.float64))

    def _set(self, name, raw, dtype, data):
        kind, size, _ = self._values(name)
        assert kind == data, f"{name}: wrong attribute type"
        values = np.frombuffer(raw, dtype=dtype)
        assert values.size == self.n * size, f"{name}: {values.size} values for {self.n} points x {size}"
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


_state = {"fps": 24.0}


def fps():
    return _state["fps"]


def frameToTime(frame):  # noqa: N802
    return (frame - 1) / _state["fps"]


class hipFile:  # noqa: N801
    @staticmethod
    def basename():
        return "shot010.hip"
