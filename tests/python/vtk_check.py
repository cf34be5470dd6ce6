"""Reads a run's ParaView collection with the VTK library (an independent reader) and prints, as JSON,
what it found: per dataset of the .pvd, its type, point and cell counts, the arrays and a few values.
Usage: python3 vtk_check.py RUN.pvd"""

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk
from vtk.util.numpy_support import vtk_to_numpy


def read(path):
    reader = vtk.vtkXMLUnstructuredGridReader() if path.suffix == ".vtu" else vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    if reader.GetErrorCode() != 0:
        raise SystemExit(f"{path}: VTK reader error {reader.GetErrorCode()}")
    return reader.GetOutput()


def main():
    pvd = Path(sys.argv[1])
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection", "not a VTK collection"
    out = []
    for ds in root.iter("DataSet"):
        path = pvd.parent / ds.get("file")
        data = read(path)
        cells = data.GetCellData()
        arrays = {}
        for k in range(cells.GetNumberOfArrays()):
            a = cells.GetArray(k)
            values = vtk_to_numpy(a)
            arrays[a.GetName()] = {
                "components": a.GetNumberOfComponents(),
                "tuples": a.GetNumberOfTuples(),
                "min": float(values.min()) if values.size else None,
                "max": float(values.max()) if values.size else None,
                "first": values.reshape(a.GetNumberOfTuples(), -1)[0].tolist() if values.size else None,
            }
            if a.GetName() == "kind":
                kinds = {}
                for v in values.tolist():
                    kinds[str(int(v))] = kinds.get(str(int(v)), 0) + 1
                arrays["kind"]["counts"] = kinds
        bounds = data.GetBounds()
        out.append(
            {
                "file": ds.get("file"),
                "timestep": float(ds.get("timestep")),
                "part": int(ds.get("part")),
                "class": data.GetClassName(),
                "points": data.GetNumberOfPoints(),
                "cells": data.GetNumberOfCells(),
                "lines": data.GetNumberOfLines() if hasattr(data, "GetNumberOfLines") else None,
                "polys": data.GetNumberOfPolys() if hasattr(data, "GetNumberOfPolys") else None,
                "bounds": list(bounds),
                "arrays": arrays,
            }
        )
    print(json.dumps(out))


main()
