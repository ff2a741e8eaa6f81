"""The core's Embree adapter and embreex's own Python API must agree on the same rays and mesh."""
import numpy as np
import pytest
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh

import adrrs_core as core
from scenes.spec import unit_cube


def random_mesh(rng, triangles=400):
    # A jittered sphere-like cloud of triangles: overlapping, varied orientation and size.
    centers = rng.normal(size=(triangles, 3))
    centers /= np.linalg.norm(centers, axis=1, keepdims=True)
    corners = centers[:, None, :] + 0.25 * rng.normal(size=(triangles, 3, 3))
    positions = corners.reshape(-1, 3).astype(np.float32)
    return positions, np.arange(3 * triangles, dtype=np.uint32).reshape(-1, 3)


def rays(rng, count=20000):
    origins = rng.uniform(-3, 3, size=(count, 3)).astype(np.float32)
    targets = rng.uniform(-1, 1, size=(count, 3))
    dirs = targets - origins
    return origins, (dirs / np.linalg.norm(dirs, axis=1, keepdims=True)).astype(np.float32)


def embreex_hits(positions, triangles, origins, dirs):
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, positions, triangles.astype(np.int32))
    result = scene.run(origins, dirs, output=1)
    t = np.where(result["geomID"] >= 0, result["tfar"], np.inf)
    return t, result["primID"]


def test_same_hits_as_embreex(rng):
    positions, triangles = random_mesh(rng)
    origins, dirs = rays(rng)
    scene = core.Scene()
    scene.add_material("diffuse")
    mesh = scene.add_mesh(positions, triangles, np.zeros(len(triangles), np.uint32))
    scene.add_instance(mesh, np.eye(4))
    ours = scene.intersect(origins, dirs)
    t_ref, prim_ref = embreex_hits(positions, triangles, origins, dirs)

    hit = np.isfinite(t_ref)
    assert 0.2 < hit.mean() < 0.99, "the test rays should both hit and miss"
    assert np.array_equal(np.isfinite(ours["t"]), hit)
    np.testing.assert_allclose(ours["t"][hit], t_ref[hit], rtol=1e-5)
    assert (ours["triangle"][hit] == prim_ref[hit]).mean() > 0.9999
    assert (ours["triangle"][~hit] == -1).all() and (ours["instance"][hit] == 0).all()


def test_instanced_mesh_matches_pre_transformed_geometry(rng):
    """Two instances of one mesh (an Embree instance each) against embreex with the vertices moved."""
    positions, triangles = random_mesh(rng, 200)
    a, b = np.eye(4), np.eye(4)
    a[:3, 3] = (-2.0, 0.0, 0.0)
    b[:3, :3] = np.array([[0, -1.5, 0], [1.5, 0, 0], [0, 0, 1.5]])
    b[:3, 3] = (2.0, 0.5, 0.0)
    scene = core.Scene()
    scene.add_material("diffuse")
    mesh = scene.add_mesh(positions, triangles, np.zeros(len(triangles), np.uint32))
    scene.add_instance(mesh, a)
    scene.add_instance(mesh, b)
    counts = scene.commit()
    assert counts["shared_meshes"] == 1 and counts["baked_instances"] == 0, "instanced geometry must be shared"

    def moved(m):
        return (positions @ m[:3, :3].T + m[:3, 3]).astype(np.float32)

    both = np.concatenate([moved(a), moved(b)])
    both_tris = np.concatenate([triangles, triangles + len(positions)])
    origins = rng.uniform(-5, 5, size=(20000, 3)).astype(np.float32)
    targets = rng.uniform((-3.5, -1.5, -1.5), (3.5, 2.0, 1.5), size=(20000, 3))
    dirs = targets - origins
    dirs = (dirs / np.linalg.norm(dirs, axis=1, keepdims=True)).astype(np.float32)
    ours = scene.intersect(origins, dirs)
    t_ref, prim_ref = embreex_hits(both, both_tris, origins, dirs)
    hit = np.isfinite(t_ref)
    assert 0.2 < hit.mean() < 0.99
    agree = np.isfinite(ours["t"]) == hit
    assert agree.mean() > 0.9995
    both_hit = hit & np.isfinite(ours["t"])
    np.testing.assert_allclose(ours["t"][both_hit], t_ref[both_hit], rtol=1e-4)
    ours_global = ours["triangle"] + ours["instance"] * len(triangles)
    assert (ours_global[both_hit] == prim_ref[both_hit]).mean() > 0.999


def edge_rays(rng, positions, triangles, count):
    """Rays from random points inside a convex closed mesh towards random points on its edges: the rays a
    non-watertight triangle test lets slip between two neighbouring triangles."""
    p = positions.astype(np.float64)
    edges = np.unique(np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    lo, hi = p.min(0), p.max(0)
    origins = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), size=(count, 3))
    e = edges[rng.integers(len(edges), size=count)]
    t = rng.uniform(0.0, 1.0, size=(count, 1))
    dirs = p[e[:, 0]] * (1.0 - t) + p[e[:, 1]] * t - origins
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return origins.astype(np.float32), dirs.astype(np.float32)


@pytest.mark.parametrize("instances", [1, 2], ids=["baked", "shared"])
def test_closed_mesh_does_not_leak_at_its_edges(rng, instances):
    """A ray from inside a closed box always hits it, also through the box's edges (Embree's robust mode,
    which the adapter sets for every scene; Cycles does too). Without it 1.4% of these rays got through
    (137,125 of 10 M, measured with the flag removed): in an interior lit only through an opening such a
    leak is light that should not be there. Robust mode costs ~15% of a Cornell-box render; kept."""
    cube = unit_cube(0, "box")
    positions = (cube.positions * 2.0 + np.array([0.3, -0.2, 0.1])).astype(np.float32)
    scene = core.Scene()
    scene.add_material("diffuse")
    mesh = scene.add_mesh(positions, cube.triangles.astype(np.uint32), np.zeros(len(cube.triangles), np.uint32))
    offsets = [np.zeros(3), np.array([10.0, 0.0, 0.0])][:instances]
    for offset in offsets:
        m = np.eye(4)
        m[:3, 3] = offset
        scene.add_instance(mesh, m)
    counts = scene.commit()
    assert counts["shared_meshes"] == (1 if instances == 2 else 0)
    for offset in offsets:
        origins, dirs = edge_rays(rng, positions, cube.triangles, 200_000)
        hits = scene.intersect(origins + offset.astype(np.float32), dirs)
        assert np.isfinite(hits["t"]).all(), f"{int(np.isinf(hits['t']).sum())} of 200,000 rays leaked out of the box"


def test_packets_answer_as_single_rays(rng):
    """The adapter's 8-wide packets (rtcIntersect8 / rtcOccluded8) against its one-ray calls on the same
    rays: baked and instanced geometry, a ray count that leaves the last packet partly empty, and rays
    Embree must not see (NaN, zero direction) mixed into full packets."""
    positions, triangles = random_mesh(rng, 300)
    scene = core.Scene()
    scene.add_material("diffuse")
    mesh = scene.add_mesh(positions, triangles, np.zeros(len(triangles), np.uint32))
    shared = scene.add_mesh(positions * 0.5, triangles, np.zeros(len(triangles), np.uint32))
    scene.add_instance(mesh, np.eye(4))
    for x in (-3.0, 3.0):
        m = np.eye(4)
        m[:3, 3] = (x, 0.0, 0.0)
        scene.add_instance(shared, m)
    origins, dirs = rays(rng, 20000 + 7)
    origins[5] = np.nan
    dirs[40] = 0.0
    for tnear, tfar in ((0.0, np.inf), (0.5, 4.0)):
        one = scene.intersect(origins, dirs, tnear, tfar)
        packed = scene.intersect(origins, dirs, tnear, tfar, packets=True)
        assert 0.2 < np.isfinite(one["t"]).mean() < 0.99 and set(one["instance"]) >= {0, 1, 2}
        for key in ("triangle", "instance"):
            np.testing.assert_array_equal(packed[key], one[key], err_msg=key)
        hit = np.isfinite(one["t"])
        np.testing.assert_array_equal(np.isfinite(packed["t"]), hit)
        for key in ("t", "u", "v"):  # the packet kernels may round differently from the one-ray kernel
            np.testing.assert_allclose(packed[key][hit], one[key][hit], rtol=1e-6, atol=1e-6, err_msg=key)
        assert one["triangle"][5] == -1 and one["triangle"][40] == -1
        blocked = scene.occluded(origins, dirs, tnear, tfar)
        np.testing.assert_array_equal(blocked.astype(bool), np.isfinite(one["t"]))
        np.testing.assert_array_equal(scene.occluded(origins, dirs, tnear, tfar, packets=True), blocked)
