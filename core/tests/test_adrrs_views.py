"""ADRRS views (data_passes.h): what the learned roulette decided, per pixel.

The known answer: the two rooms seen through their missing front wall (scenes/two_rooms.build_open). In
the lit room a continuation brings back about what the pixel already holds (the window passes it), and
where the lamp lights the surface directly the continuation's share is small (roulette). In the room lit
only through the gap, the pixel value is a faint average: the few paths that find the gap bring back far
more than it (they split), the many that stay in the dark bring back less (roulette). So the unlit room
has the larger split factor and tree size and the smaller survival. Each region's mean is compared with a
margin of 4 standard errors of the difference (pixels as independent estimates; fixed seed)."""
import numpy as np
import pytest

import adrrs_core as core
from render_helpers import make_settings
from scenes import two_rooms
from scenes.spec import to_core

VIEWS = sorted(n for n in core.DATA_PASSES if n.startswith("adrrs_"))
W, H = 64, 32


def render(roulette, samples=64, **settings):
    scene, camera = to_core(two_rooms.build_open(W, H))
    session = core.RenderSession(scene, camera, make_settings(samples=samples, seed=5, roulette=roulette,
                                                              data_passes=VIEWS, **settings))
    session.start()
    session.wait()
    return session


def regions(values):
    """(lit room, unlit room) pixels, away from the image's border and the dividing wall."""
    return values[4:H - 4, 4:W // 2 - 4].ravel(), values[4:H - 4, W // 2 + 4:W - 4].ravel()


def difference_in_errors(a, b):
    """(mean(a) - mean(b)) over the standard error of that difference."""
    return (a.mean() - b.mean()) / np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)


@pytest.mark.statistical
@pytest.mark.parametrize("roulette", ["adrrs", "ears"])
def test_the_unlit_room_splits_and_kills_more(roulette):
    s = render(roulette)
    views = {name: s.data_pass(name)[..., 0] for name in VIEWS}
    lit, unlit = regions(views["adrrs_split_factor"])
    assert difference_in_errors(unlit, lit) > 4.0, (lit.mean(), unlit.mean())
    lit, unlit = regions(views["adrrs_survival"])
    assert difference_in_errors(lit, unlit) > 4.0, (lit.mean(), unlit.mean())
    lit, unlit = regions(views["adrrs_tree_size"])
    assert difference_in_errors(unlit, lit) > 4.0, (lit.mean(), unlit.mean())
    # The cache knows the lit room is the bright one. I is the image so far smoothed (rebuilt as the
    # samples double), plus a floor of pixel_estimate_floor x its mean (pixel_estimate.cpp): the same in
    # expectation as the final image.
    lit, unlit = regions(s.data_pass("adrrs_adjoint").mean(axis=2))
    assert lit.mean() > 5 * unlit.mean()
    image = s.image()[..., :3].mean(axis=2)
    floor = core.RenderSettings().pixel_estimate_floor * image.mean()
    for estimate, rendered in zip(regions(views["adrrs_pixel_estimate"]), regions(image)):
        assert abs((estimate.mean() - floor) / rendered.mean() - 1) < 0.25, (estimate.mean(), floor, rendered.mean())
    # A trained cache of a closed scene decides nearly everywhere. What falls back here are vertices of one
    # surface orientation the training passes rarely reach: all finer cells unreliable, and so is its
    # scene-wide cell, near the relative-error limit (0.31 against 0.3, 695 records, at resolution 16).
    # Whether that one cell passes moves the share between 0.1% and 1% (cache resolutions 4 to 64 on this
    # seed); 2% still says nearly everywhere without hanging on it.
    assert views["adrrs_fallbacks"].mean() < 0.02
    # Survival and split factors are probabilities and factors within the caps.
    settings = core.RenderSettings()
    assert views["adrrs_survival"].min() >= settings.survival_floor and views["adrrs_survival"].max() <= 1.0
    assert views["adrrs_split_factor"].min() >= 1.0
    assert views["adrrs_split_factor"].max() <= settings.max_split


def test_tree_sizes_add_up_to_the_paths_traced():
    s = render("adrrs", samples=16)
    stats = s.stats()
    traced = stats["paths"] + stats["adrrs"]["split_copies"]
    tree = s.data_pass("adrrs_tree_size")[..., 0].astype(np.float64) * s.sample_counts()
    assert abs(tree.sum() - traced) <= 1e-5 * traced


def test_a_poisoned_cache_falls_back_everywhere():
    # A NaN cache never decides (path_tracer.cpp): every decision past the primary hit is a fallback.
    views = render("adrrs", samples=16, cache_poison="nan")
    fallbacks = views.data_pass("adrrs_fallbacks")[..., 0]
    lit, unlit = regions(fallbacks)
    assert lit.min() == 1.0 and unlit.min() == 1.0
    assert np.all(views.data_pass("adrrs_split_factor") == 1.0)


def test_classic_roulette_shows_no_decisions():
    s = render("classic", samples=8)
    assert np.all(s.data_pass("adrrs_split_factor") == 1.0) and np.all(s.data_pass("adrrs_survival") == 1.0)
    assert np.all(s.data_pass("adrrs_tree_size") == 1.0) and np.all(s.data_pass("adrrs_fallbacks") == 0.0)
    assert np.all(s.data_pass("adrrs_adjoint") == 0.0) and np.all(s.data_pass("adrrs_pixel_estimate") == 0.0)


def test_views_leave_the_image_alone():
    scene, camera = to_core(two_rooms.build_open(W, H))
    images = []
    for passes in ([], VIEWS):
        session = core.RenderSession(scene, camera, make_settings(samples=8, seed=2, roulette="adrrs",
                                                                  data_passes=passes))
        session.start()
        session.wait()
        images.append(session.image())
    assert np.array_equal(*images)


def test_a_view_not_asked_for_is_refused():
    s = render("classic", samples=1)
    s2 = core.RenderSession(*to_core(two_rooms.build_open(8, 4)), make_settings(samples=1))
    s2.start()
    s2.wait()
    for name in ("adrrs_adjoint", "adrrs_split_factor"):
        with pytest.raises(ValueError, match="not enabled"):
            s2.data_pass(name)
    assert s.data_pass("adrrs_adjoint").shape == (H, W, 3)
