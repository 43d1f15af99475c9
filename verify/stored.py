"""A report's stored results: results.json for people and programs, its long number series beside it.

Every list of more than ARRAY_MIN numbers in the results (the time series w(t), phi(t) and the like)
and every kept shape (base64 float32) goes into results.npz (numpy's compressed archive), and
results.json holds {"$array": name} in its place, with the archive's SHA-256, so that a results.json
is only read with its own archive. `split` and `join` are exact inverses: float64 and int64 arrays
give the same Python numbers back.
"""
from __future__ import annotations

import base64
import hashlib
import io

import numpy as np

ARRAY_MIN = 64
ARCHIVE = "results.npz"
SHAPE_KEYS = ("deflection_float32",)        # base64 float32 strings (verify/ancf_cases.py keeps_shape)


def _numeric(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def split(tree) -> tuple[object, dict]:
    """(the tree with its long series replaced by {"$array": name}, name -> numpy array)."""
    arrays = {}

    def walk(x, path):
        if isinstance(x, dict):
            out = {}
            for k, v in x.items():
                if k in SHAPE_KEYS and isinstance(v, str):
                    name = f"{path}/{k}"
                    arrays[name] = np.frombuffer(base64.b64decode(v), dtype="<f4")
                    out[k] = {"$array": name, "encoding": "base64-float32"}
                else:
                    out[k] = walk(v, f"{path}/{k}")
            return out
        if isinstance(x, list):
            if len(x) > ARRAY_MIN and all(_numeric(v) for v in x):
                arrays[path] = np.array(x, dtype=np.int64 if all(isinstance(v, int) for v in x) else np.float64)
                return {"$array": path}
            return [walk(v, f"{path}[{i}]") for i, v in enumerate(x)]
        return x
    return walk(tree, ""), arrays


def join(tree, arrays) -> object:
    """The inverse of split; ValueError naming a series the archive lacks."""
    def walk(x):
        if isinstance(x, dict):
            if "$array" in x and set(x) <= {"$array", "encoding"}:
                name = x["$array"]
                if name not in arrays:
                    raise ValueError(f"{ARCHIVE} lacks the series {name!r} that results.json names")
                a = arrays[name]
                if x.get("encoding") == "base64-float32":
                    return base64.b64encode(np.asarray(a, dtype="<f4").tobytes()).decode()
                return a.tolist()
            return {k: walk(v) for k, v in x.items()}
        if isinstance(x, list):
            return [walk(v) for v in x]
        return x
    return walk(tree)


def archive_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **{f"a{i}": a for i, a in enumerate(arrays.values())},
                        names=np.array(list(arrays), dtype=str))
    return buf.getvalue()


def read_archive(data: bytes) -> dict:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        names = [str(n) for n in z["names"]]
        return {name: z[f"a{i}"] for i, name in enumerate(names)}


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()
