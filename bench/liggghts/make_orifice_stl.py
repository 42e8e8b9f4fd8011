#!/usr/bin/env python3
"""Write orifice_plate.stl (ASCII): two boxes, the orifice plate of the
reference-like slab. Plate x 0.095..0.105 m; it blocks y 0..0.0088 and
y 0.0132..0.022 (open gap 4.4 mm = 20 % of the 22 mm height); full z
thickness 0..0.0012 m. Normals point out of the solid.

The faces lying in z = 0 and z = 0.0012 (on the periodic boundaries) are
left out by default: particles can never reach them (they lie inside the
plate's footprint) and on a periodic seam they only add edge contacts.
Pass --with-z-faces to write closed boxes."""
import sys

X0, X1 = 0.095, 0.105
Z0, Z1 = 0.0, 0.0012
BOXES = [("lower", 0.0, 0.0088), ("upper", 0.0132, 0.022)]


MAXEDGE = 1.0e-3   # longest in-plane edge of a sub-quad (m)
NZ = 2             # sub-quads through the 1.2 mm thickness


def lerp(a, b, t):
    return tuple(a[k] + (b[k] - a[k]) * t for k in range(3))


def quad(p0, p1, p2, p3, n):
    """Triangles of the planar quad p0-p1-p2-p3 (counter-clockwise seen from
    the side n points to), subdivided into a grid so that every triangle has
    a small bounding radius. LIGGGHTS builds periodic ghost images of mesh
    elements out to (bounding radius + half neighbour cutoff); with 8.8 mm
    long triangles in a 1.2 mm periodic slab it needs several images whose
    centres fall outside its mesh bin grid and it aborts with
    'assertion failed (region_neighbor_list_I.h:165)'."""
    def edge_len(a, b):
        return sum((a[k] - b[k]) ** 2 for k in range(3)) ** 0.5

    def nseg(a, b):
        # edges along z get NZ pieces, in-plane edges pieces <= MAXEDGE
        if abs(a[2] - b[2]) > 0 and a[0] == b[0] and a[1] == b[1]:
            return NZ
        return max(1, int(-(-edge_len(a, b) // MAXEDGE)))

    nu, nv = nseg(p0, p1), nseg(p1, p2)
    tris = []
    for i in range(nu):
        for j in range(nv):
            def P(u, v):
                return lerp(lerp(p0, p1, u), lerp(p3, p2, u), v)
            a = P(i / nu, j / nv)
            b = P((i + 1) / nu, j / nv)
            c = P((i + 1) / nu, (j + 1) / nv)
            d = P(i / nu, (j + 1) / nv)
            tris += [(n, (a, b, c)), (n, (a, c, d))]
    return tris


def box(x0, x1, y0, y1, z0, z1, zfaces):
    t = []
    t += quad((x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0), (-1, 0, 0))
    t += quad((x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1), (1, 0, 0))
    t += quad((x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1), (0, -1, 0))
    t += quad((x0, y1, z0), (x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (0, 1, 0))
    if zfaces:
        t += quad((x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0), (0, 0, -1))
        t += quad((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1), (0, 0, 1))
    return t


def main():
    zfaces = "--with-z-faces" in sys.argv
    out = [a for a in sys.argv[1:] if not a.startswith("--")]
    path = out[0] if out else "orifice_plate.stl"
    with open(path, "w") as f:
        f.write("solid orifice_plate\n")
        for _, y0, y1 in BOXES:
            for n, tri in box(X0, X1, y0, y1, Z0, Z1, zfaces):
                f.write("  facet normal %g %g %g\n    outer loop\n" % n)
                for p in tri:
                    f.write("      vertex %.6e %.6e %.6e\n" % p)
                f.write("    endloop\n  endfacet\n")
        f.write("endsolid orifice_plate\n")


if __name__ == "__main__":
    main()
