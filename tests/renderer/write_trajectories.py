#!/usr/bin/python3
"""Writes the binary trajectories the loader tests read, each beside a LAMMPS text dump of the
same run (positions printed with 6 significant digits, as `dump custom` does by default).

  write_trajectories.py h5md OUT     traj.h5md, fixed.h5md, bad files (+ traj.lammpstrj)
  write_trajectories.py netcdf OUT   traj.nc (AMBER convention, classic 64-bit offset), traj4.nc
                                     (netCDF-4), scaled.nc, grow.nc, bad files (+ traj.lammpstrj)
  write_trajectories.py netcdf-append OUT   grow.nc gains a frame

Debian's lammps has no h5md or netcdf dump style, so these follow the formats' specifications
with Debian's python3-h5py and python3-netcdf4: H5MD 1.1 (nongnu.org/h5md) and the AMBER
NetCDF trajectory convention 1.0 (ambermd.org/netcdf/nctraj.xhtml), with the extensions
LAMMPS's dump netcdf writes (per-atom `type`, `id` and other per-atom variables).
"""
import os
import sys

import numpy as np

FRAMES, ATOMS, BOX = 4, 500, 20.0


def run():
    """A small deterministic 'run': positions, types, ids (atoms listed in another order each
    frame, as LAMMPS may write them), a per-atom charge."""
    rng = np.random.default_rng(7)
    types = rng.integers(1, 4, ATOMS)
    ids = np.arange(1, ATOMS + 1)
    frames = []
    pos = rng.uniform(0.0, BOX, (ATOMS, 3))
    for t in range(FRAMES):
        pos = (pos + rng.normal(0.0, 0.1, (ATOMS, 3))) % BOX
        order = rng.permutation(ATOMS)
        charge = rng.normal(0.0, 1.0, ATOMS)
        frames.append({"step": 1000 + 50 * t, "time": 0.005 * (1000 + 50 * t), "order": order,
                       "pos": pos[order], "id": ids[order], "type": types[order], "charge": charge[order]})
    return frames


def write_text(frames, path):
    with open(path, "w") as f:
        for fr in frames:
            f.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\n" % (fr["step"], ATOMS))
            f.write("ITEM: BOX BOUNDS pp pp pp\n0 %g\n0 %g\n0 %g\n" % (BOX, BOX, BOX))
            f.write("ITEM: ATOMS id type x y z q\n")
            for i in range(ATOMS):
                p = fr["pos"][i]
                f.write("%d %d %g %g %g %g\n" % (fr["id"][i], fr["type"][i], p[0], p[1], p[2], fr["charge"][i]))


def h5md(out):
    import h5py
    frames = run()
    write_text(frames, os.path.join(out, "traj.lammpstrj"))
    steps = np.array([fr["step"] for fr in frames], dtype="i8")
    times = np.array([fr["time"] for fr in frames], dtype="f8")

    def header(f):
        h = f.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], dtype="i4")
        h.create_group("author").attrs["name"] = "glyphcast tests"
        c = h.create_group("creator")
        c.attrs["name"] = "write_trajectories.py"
        c.attrs["version"] = "1"

    with h5py.File(os.path.join(out, "traj.h5md"), "w") as f:
        header(f)
        p = f.create_group("particles/all")
        box = p.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array([b"periodic"] * 3)
        edges = box.create_group("edges")
        edges["step"] = steps
        edges["time"] = times
        edges["value"] = np.full((FRAMES, 3), BOX)
        pos = p.create_group("position")
        pos["step"] = steps
        pos["time"] = times
        pos.create_dataset("value", data=np.stack([fr["pos"] for fr in frames]), chunks=(1, ATOMS, 3), compression="gzip")
        ident = p.create_group("id")
        ident["step"] = pos["step"]  # hard links, as the specification suggests
        ident["time"] = pos["time"]
        ident["value"] = np.stack([fr["id"] for fr in frames]).astype("i4")
        species = p.create_group("species")
        species["step"] = pos["step"]
        species["time"] = pos["time"]
        species["value"] = np.stack([fr["type"] for fr in frames]).astype("i4")
        q = p.create_group("charge")
        q["step"] = pos["step"]
        q["time"] = pos["time"]
        q["value"] = np.stack([fr["charge"] for fr in frames]).astype("f4")
        v = p.create_group("velocity")  # a vector per particle: not a colour
        v["step"] = pos["step"]
        v["time"] = pos["time"]
        v["value"] = np.zeros((FRAMES, ATOMS, 3), dtype="f4")

    # Fixed-interval step and time (scalars with an offset), float32 positions of the first
    # frame's atom order throughout, 0-based species fixed in time, no ids.
    with h5py.File(os.path.join(out, "fixed.h5md"), "w") as f:
        header(f)
        p = f.create_group("particles/atoms")
        pos = p.create_group("position")
        step = pos.create_dataset("step", data=np.int64(50))
        step.attrs["offset"] = np.int64(1000)
        tm = pos.create_dataset("time", data=np.float64(0.25))
        tm.attrs["offset"] = np.float64(5.0)
        order = frames[0]["order"]
        pos["value"] = np.stack([fr["pos"][np.argsort(fr["order"])][order] for fr in frames]).astype("f4")
        p["species"] = (frames[0]["type"] - 1).astype("i4")

    # Files that are wrong in one way each.
    with h5py.File(os.path.join(out, "plain.h5"), "w") as f:  # HDF5, not H5MD
        f["data"] = np.zeros(3)
    with h5py.File(os.path.join(out, "flat.h5md"), "w") as f:  # 2-D positions
        header(f)
        f["particles/all/position/value"] = np.zeros((2, 10, 2))
    with h5py.File(os.path.join(out, "lying.h5md"), "w") as f:  # species for other atoms
        header(f)
        f["particles/all/position/value"] = np.zeros((2, 10, 3))
        f["particles/all/species"] = np.ones(9, dtype="i4")


def netcdf(out):
    import netCDF4
    frames = run()
    write_text(frames, os.path.join(out, "traj.lammpstrj"))

    def write(path, fmt, scaled=False):
        with netCDF4.Dataset(path, "w", format=fmt) as d:
            d.Conventions = "AMBER"
            d.ConventionVersion = "1.0"
            d.program = "write_trajectories.py"
            d.programVersion = "1"
            d.createDimension("frame", None)
            d.createDimension("spatial", 3)
            d.createDimension("atom", ATOMS)
            d.createDimension("cell_spatial", 3)
            d.createDimension("cell_angular", 3)
            d.createDimension("label", 5)
            sp = d.createVariable("spatial", "S1", ("spatial",))
            sp[:] = np.array([b"x", b"y", b"z"])
            t = d.createVariable("time", "f4", ("frame",))
            t.units = "picosecond"
            c = d.createVariable("coordinates", "f4", ("frame", "atom", "spatial"))
            c.units = "angstrom"
            if scaled:
                c.scale_factor = np.float32(0.5)
            cl = d.createVariable("cell_lengths", "f8", ("frame", "cell_spatial"))
            ca = d.createVariable("cell_angles", "f8", ("frame", "cell_angular"))
            ty = d.createVariable("type", "i4", ("frame", "atom"))
            ident = d.createVariable("id", "i4", ("frame", "atom"))
            q = d.createVariable("q", "f4", ("frame", "atom"))
            vel = d.createVariable("velocities", "f4", ("frame", "atom", "spatial"))
            for k, fr in enumerate(frames):
                t[k] = fr["time"]
                c[k] = fr["pos"]  # with scale_factor set, netCDF4 stores pos / scale_factor
                cl[k] = [BOX, BOX, BOX]
                ca[k] = [90.0, 90.0, 90.0]
                ty[k] = fr["type"]
                ident[k] = fr["id"]
                q[k] = fr["charge"]
                vel[k] = np.zeros((ATOMS, 3))

    write(os.path.join(out, "traj.nc"), "NETCDF3_64BIT_OFFSET")
    write(os.path.join(out, "traj4.nc"), "NETCDF4")
    write(os.path.join(out, "scaled.nc"), "NETCDF3_64BIT_OFFSET", scaled=True)
    # Not AMBER, and coordinates of the wrong shape.
    with netCDF4.Dataset(os.path.join(out, "other.nc"), "w", format="NETCDF3_CLASSIC") as d:
        d.Conventions = "CF-1.8"
        d.createDimension("x", 3)
        d.createVariable("x", "f4", ("x",))
    with netCDF4.Dataset(os.path.join(out, "flat.nc"), "w", format="NETCDF3_CLASSIC") as d:
        d.Conventions = "AMBER"
        d.createDimension("frame", None)
        d.createDimension("atom", 10)
        d.createDimension("spatial", 3)
        d.createVariable("coordinates", "f4", ("atom", "spatial"))
    # A run still writing: two frames now, netcdf-append adds the next.
    with netCDF4.Dataset(os.path.join(out, "grow.nc"), "w", format="NETCDF3_64BIT_OFFSET") as d:
        d.Conventions = "AMBER"
        d.ConventionVersion = "1.0"
        d.createDimension("frame", None)
        d.createDimension("spatial", 3)
        d.createDimension("atom", ATOMS)
        c = d.createVariable("coordinates", "f4", ("frame", "atom", "spatial"))
        for k in range(2):
            c[k] = frames[k]["pos"]


def netcdf_append(out):
    import netCDF4
    frames = run()
    with netCDF4.Dataset(os.path.join(out, "grow.nc"), "a") as d:
        c = d.variables["coordinates"]
        c[c.shape[0]] = frames[c.shape[0]]["pos"]


if __name__ == "__main__":
    kind, out = sys.argv[1], sys.argv[2]
    {"h5md": h5md, "netcdf": netcdf, "netcdf-append": netcdf_append}[kind](out)
