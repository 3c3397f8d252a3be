"""Vertices of the PLY files the regression export writes (numpy only)."""
import numpy as np


def read_ply_vertices(path):
    """Vertices of a PLY (ascii or binary_little_endian) written by the export: float x, y, z first."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode("ascii").strip()
            header.append(line)
            if line == "end_header":
                break
        fmt = next(l for l in header if l.startswith("format")).split()[1]
        count = 0
        props = []
        in_vertex = False
        for l in header:
            p = l.split()
            if p[0] == "element":
                in_vertex = p[1] == "vertex"
                if in_vertex:
                    count = int(p[2])
            elif p[0] == "property" and in_vertex:
                props.append((p[1], p[2]))
        if fmt == "ascii":
            rows = [f.readline().split() for _ in range(count)]
            return np.array([[float(r[0]), float(r[1]), float(r[2])] for r in rows], dtype=np.float64)
        sizes = {"float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8", "uchar": "u1", "uint8": "u1",
                 "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4", "short": "<i2", "ushort": "<u2"}
        dtype = np.dtype([(name, sizes[t]) for t, name in props])
        data = np.frombuffer(f.read(count * dtype.itemsize), dtype=dtype, count=count)
        return np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float64)
