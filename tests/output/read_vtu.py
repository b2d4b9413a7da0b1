#!/usr/bin/python3
"""Independent check of lpm's VTK output, with a library that is not ours.

    read_vtu.py [--reader vtk|meshio] FILE.vtu EXPECTED.json
        Read FILE.vtu with VTK's own XML reader (python3-vtk9; meshio if VTK is missing) and
        compare it with EXPECTED.json:
          {"num_points": N, "time": t, "points": [x0,y0,z0, ...],
           "point_data": {"name": {"type": "Float64|Float32|Int32|UInt8", "components": k,
                                   "values": [flat, tuple-major]}, ...},
           "lines": [a0,b0, a1,b1, ...]}
        Cells must be N VTK_VERTEX cells (cell i = point i) followed by one VTK_LINE per pair.
        Integers must match exactly; floating-point values to 1e-12 relative.

    read_vtu.py [--reader vtk|meshio] FILE.pvd EXPECTED.json
        Parse the ParaView collection with xml.etree and compare its DataSets with
          {"entries": [[time, "relative/file.vtu"], ...]}
        (in order); then read every listed .vtu and check that its TimeValue equals its timestep.

Exit status: 0 all matched, 1 mismatch (printed), 2 usage error or no reader available.
"""
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

RTOL = 1e-12
FAILURES = []


def fail(message):
    FAILURES.append(message)
    if len(FAILURES) <= 50:
        print("MISMATCH: " + message)


def close(a, b):
    a, b = float(a), float(b)
    if a == b:
        return True
    return abs(a - b) <= RTOL * max(abs(a), abs(b))


def compare_values(what, got, expected, is_float):
    got = [v for v in got]
    if len(got) != len(expected):
        fail(f"{what}: {len(got)} values, expected {len(expected)}")
        return
    bad = 0
    for i, (g, e) in enumerate(zip(got, expected)):
        ok = close(g, e) if is_float else int(g) == int(e)
        if not ok:
            bad += 1
            if bad <= 5:
                fail(f"{what}[{i}] = {g!r}, expected {e!r}")
    if bad > 5:
        fail(f"{what}: {bad} values differ in all")


# ---------------------------------------------------------------------------------------------
# Readers: each returns a dict with numpy arrays
#   points (N,3) float64, point_data {name: (dtype name, components, flat array)},
#   cell_types (C,), connectivity (flat), offsets (C,) end offsets, time float
# ---------------------------------------------------------------------------------------------


def read_with_vtk(path):
    import vtk
    from vtk.util import numpy_support

    log = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(log)
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    messages = log.GetOutput()
    if messages.strip():
        fail(f"{path}: VTK reported: {messages.strip()}")
    grid = reader.GetOutput()

    type_names = {
        vtk.VTK_DOUBLE: "Float64",
        vtk.VTK_FLOAT: "Float32",
        vtk.VTK_INT: "Int32",
        vtk.VTK_UNSIGNED_CHAR: "UInt8",
    }
    result = {}
    n = grid.GetNumberOfPoints()
    pts = grid.GetPoints()
    if pts is None or n == 0:
        import numpy as np

        result["points"] = np.zeros((0, 3))
    else:
        if pts.GetData().GetDataType() != vtk.VTK_DOUBLE:
            fail(f"{path}: points are not Float64")
        result["points"] = numpy_support.vtk_to_numpy(pts.GetData()).reshape(-1, 3)
    pd = grid.GetPointData()
    result["point_data"] = {}
    for i in range(pd.GetNumberOfArrays()):
        array = pd.GetAbstractArray(i)
        result["point_data"][array.GetName()] = (
            type_names.get(array.GetDataType(), array.GetDataTypeAsString()),
            array.GetNumberOfComponents(),
            numpy_support.vtk_to_numpy(array).reshape(-1) if array.GetNumberOfTuples() else [],
        )
    cells = grid.GetCells()
    import numpy as np

    if grid.GetNumberOfCells() == 0 or cells is None:
        result["cell_types"] = np.zeros(0)
        result["connectivity"] = np.zeros(0)
        result["offsets"] = np.zeros(0)
    else:
        result["cell_types"] = numpy_support.vtk_to_numpy(grid.GetCellTypesArray())
        result["connectivity"] = numpy_support.vtk_to_numpy(cells.GetConnectivityArray())
        # vtkCellArray offsets have C+1 entries starting with 0; the file stores the C end offsets
        result["offsets"] = numpy_support.vtk_to_numpy(cells.GetOffsetsArray())[1:]
    time_array = grid.GetFieldData().GetArray("TimeValue")
    if time_array is None:
        fail(f"{path}: no FieldData TimeValue")
        result["time"] = float("nan")
    else:
        if time_array.GetDataType() != vtk.VTK_DOUBLE:
            fail(f"{path}: TimeValue is not Float64")
        result["time"] = time_array.GetValue(0)
    if grid.GetNumberOfPoints() != len(result["points"]):
        fail(f"{path}: point count inconsistent")
    return result


def read_with_meshio(path):
    import meshio
    import numpy as np

    mesh = meshio.read(path, file_format="vtu")
    names = {
        np.dtype(np.float64): "Float64",
        np.dtype(np.float32): "Float32",
        np.dtype(np.int32): "Int32",
        np.dtype(np.uint8): "UInt8",
    }
    result = {"points": np.asarray(mesh.points, dtype=np.float64).reshape(-1, 3), "point_data": {}}
    for name, values in mesh.point_data.items():
        values = np.asarray(values)
        components = 1 if values.ndim == 1 else int(np.prod(values.shape[1:]))
        result["point_data"][name] = (names.get(values.dtype, str(values.dtype)), components, values.reshape(-1))
    vtk_codes = {"vertex": 1, "line": 3}
    types, connectivity, offsets = [], [], []
    end = 0
    for block in mesh.cells:
        data = np.asarray(block.data)
        for cell in data:
            types.append(vtk_codes.get(block.type, -1))
            connectivity.extend(int(v) for v in cell)
            end += len(cell)
            offsets.append(end)
    result["cell_types"] = np.array(types)
    result["connectivity"] = np.array(connectivity)
    result["offsets"] = np.array(offsets)
    time = mesh.field_data.get("TimeValue")
    if time is None:
        fail(f"{path}: no FieldData TimeValue")
        result["time"] = float("nan")
    else:
        result["time"] = float(np.asarray(time).reshape(-1)[0])
    return result


def read(path, reader):
    return read_with_vtk(path) if reader == "vtk" else read_with_meshio(path)


# ---------------------------------------------------------------------------------------------


def check_vtu(path, expected, reader):
    got = read(path, reader)
    n = expected["num_points"]
    if len(got["points"]) != n:
        fail(f"{path}: {len(got['points'])} points, expected {n}")
    compare_values("points", got["points"].reshape(-1), expected["points"], True)
    if not close(got["time"], expected["time"]):
        fail(f"TimeValue = {got['time']!r}, expected {expected['time']!r}")

    expected_arrays = expected["point_data"]
    if sorted(got["point_data"]) != sorted(expected_arrays):
        fail(f"point-data arrays {sorted(got['point_data'])}, expected {sorted(expected_arrays)}")
    for name, spec in expected_arrays.items():
        if name not in got["point_data"]:
            continue
        type_name, components, values = got["point_data"][name]
        if type_name != spec["type"]:
            fail(f"{name}: type {type_name}, expected {spec['type']}")
        if n > 0 and components != spec["components"]:
            fail(f"{name}: {components} components, expected {spec['components']}")
        compare_values(name, values, spec["values"], spec["type"].startswith("Float"))

    lines = expected.get("lines", [])
    num_lines = len(lines) // 2
    compare_values("cell types", got["cell_types"], [1] * n + [3] * num_lines, False)
    compare_values("connectivity", got["connectivity"], list(range(n)) + lines, False)
    compare_values("offsets", got["offsets"], [i + 1 for i in range(n)] + [n + 2 * (j + 1) for j in range(num_lines)], False)


def check_pvd(path, expected, reader):
    root = ET.parse(path).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail(f"{path}: root is <{root.tag} type={root.get('type')!r}>, expected VTKFile Collection")
    collection = root.find("Collection")
    datasets = [] if collection is None else collection.findall("DataSet")
    got = [(float(d.get("timestep")), d.get("file")) for d in datasets]
    want = [(float(t), f) for t, f in expected["entries"]]
    if len(got) != len(want):
        fail(f"{path}: {len(got)} DataSets, expected {len(want)}")
    for i, (g, w) in enumerate(zip(got, want)):
        if g[0] != w[0] or g[1] != w[1]:
            fail(f"{path}: DataSet {i} is {g}, expected {w}")
    base = os.path.dirname(os.path.abspath(path))
    for time, file in got:
        vtu = os.path.join(base, file)
        if not os.path.exists(vtu):
            fail(f"{path}: listed file {file} does not exist")
            continue
        snapshot_time = read(vtu, reader)["time"]
        if snapshot_time != time:
            fail(f"{file}: TimeValue {snapshot_time!r} differs from its timestep {time!r}")


def available(module):
    try:
        __import__(module)
        return True
    except ImportError:
        return False


def main(argv):
    reader = None
    if len(argv) >= 2 and argv[0] == "--reader":
        reader, argv = argv[1], argv[2:]
    if len(argv) != 2:
        print(__doc__)
        return 2
    if reader is None:
        reader = "vtk" if available("vtk") else "meshio" if available("meshio") else None
    if reader not in ("vtk", "meshio") or not available(reader):
        print(f"no VTK reader available (wanted {reader or 'vtk or meshio'})")
        return 2
    path, expected_path = argv
    with open(expected_path) as f:
        expected = json.load(f)
    if path.endswith(".pvd"):
        check_pvd(path, expected, reader)
    else:
        check_vtu(path, expected, reader)
    if FAILURES:
        print(f"{path}: {len(FAILURES)} mismatches (reader: {reader})")
        return 1
    print(f"{path}: all values match (reader: {reader})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
