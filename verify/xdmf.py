"""A compact XDMF writer for ParaView (its "Xdmf Reader", VTK's vtkXdmfReader): the heavy data in one
HDF5 file beside the .xdmf, float32. A single grid's datasets are compressed (gzip with byte
shuffling); a time series is a temporal collection of grids that share one topology, each frame's
small datasets stored compact (in their HDF5 object headers: a chunked, compressed dataset per frame
costs kilobytes of bookkeeping, and a hyperslab of one large dataset is read by VTK without caching,
with an error line per frame).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

CELLS = {"line": ("Polyline", 2), "hexahedron": ("Hexahedron", 8)}
COMPRESSION = {"compression": "gzip", "compression_opts": 6, "shuffle": True}


def _item(parent, h5_name: str, path: str, array: np.ndarray) -> None:
    """A DataItem of the HDF5 dataset `path` (of `array`'s shape and type)."""
    kind = "Int" if np.issubdtype(array.dtype, np.integer) else "Float"
    item = ET.SubElement(parent, "DataItem", Dimensions=" ".join(map(str, array.shape)), NumberType=kind,
                         Precision=str(array.dtype.itemsize), Format="HDF")
    item.text = f"{h5_name}:{path}"


def _compact(h5, name: str, array: np.ndarray) -> None:
    """A small dataset kept in its object header (HDF5's compact layout, under 64 KiB)."""
    import h5py
    plist = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    plist.set_layout(h5py.h5d.COMPACT)
    space = h5py.h5s.create_simple(array.shape)
    group, _, leaf = name.rpartition("/")
    target = h5.require_group(group) if group else h5
    dataset = h5py.h5d.create(target.id, leaf.encode(), h5py.h5t.py_create(array.dtype), space, plist)
    dataset.write(h5py.h5s.ALL, h5py.h5s.ALL, np.ascontiguousarray(array))


def write(path, cell_type: str, cells, points, data: dict, times=None) -> None:
    """path (.xdmf) and path.h5. Without times: one grid, points (n, 3), data {name: (n,) or (n, 3)}.
    With times (frames,): points (frames, n, 3) and data {name: (frames, n) or (frames, n, 3)}."""
    import h5py
    path = Path(path)
    h5_path = path.with_suffix(".h5")
    topology_type, nodes = CELLS[cell_type]
    cells = np.asarray(cells, dtype=np.int32)
    points = np.asarray(points, dtype=np.float32)
    data = {name: np.asarray(v, dtype=np.float32) for name, v in data.items()}
    with h5py.File(h5_path, "w") as h5:
        h5.create_dataset("topology", data=cells, **COMPRESSION)
        for name, array in [("points", points)] + list(data.items()):
            if times is None:
                h5.create_dataset(name, data=array, **COMPRESSION)
            else:
                for k in range(len(times)):
                    _compact(h5, f"{name}/{k}", array[k])
    root = ET.Element("Xdmf", Version="2.0")
    domain = ET.SubElement(root, "Domain")
    parent = (domain if times is None else
              ET.SubElement(domain, "Grid", Name="series", GridType="Collection", CollectionType="Temporal"))
    for k, t in enumerate([None] if times is None else times):
        frame = None if times is None else k
        grid = ET.SubElement(parent, "Grid", Name="mesh" if frame is None else f"frame {k}", GridType="Uniform")
        if t is not None:
            ET.SubElement(grid, "Time", Value=f"{t:.9g}")
        topology = ET.SubElement(grid, "Topology", TopologyType=topology_type, NumberOfElements=str(len(cells)),
                                 NodesPerElement=str(nodes))
        _item(topology, h5_path.name, "/topology", cells)
        geometry = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
        at = (lambda name, a: (f"/{name}", a)) if frame is None else (lambda name, a: (f"/{name}/{k}", a[k]))
        _item(geometry, h5_path.name, *at("points", points))
        for name, values in data.items():
            vector = values.ndim == (3 if times is not None else 2)
            attribute = ET.SubElement(grid, "Attribute", Name=name, Center="Node",
                                      AttributeType="Vector" if vector else "Scalar")
            _item(attribute, h5_path.name, *at(name, values))
    ET.ElementTree(root).write(path, xml_declaration=True, encoding="utf-8")


def read(path) -> list[dict]:
    """Every time step of an XDMF file as VTK's vtkXdmfReader (ParaView's Xdmf Reader) reads it:
    [{"time", "points", "cells" (count), name: values}] (for checks: tests, the report)."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    key = vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()
    times = list(info.Get(key)) if info.Has(key) else [None]
    out = []
    for t in times:
        if t is not None:
            reader.UpdateTimeStep(t)
        else:
            reader.Update()
        grid = reader.GetOutputDataObject(0)
        if grid.IsA("vtkMultiBlockDataSet"):
            grid = grid.GetBlock(0)
        step = {"time": t, "points": vtk_to_numpy(grid.GetPoints().GetData()).astype(float),
                "cells": grid.GetNumberOfCells()}
        pd = grid.GetPointData()
        for i in range(pd.GetNumberOfArrays()):
            step[pd.GetArrayName(i)] = vtk_to_numpy(pd.GetArray(i)).astype(float)
        out.append(step)
    return out
