"""Which settings make a trained radiance cache stale (RenderSettings' roles, render_settings.h): changing
any setting except the weight window and its caps, the thread count and the ray-recording hook must
refuse the prior training, with the reason. The list of settings comes from the bindings, so a new
setting whose role was not thought through fails here."""
import adrrs_core as core
import pytest

from render_helpers import make_settings
from scenes import cornell_box
from scenes.spec import to_core

MAY_DIFFER = {"window_width", "min_survival", "max_split", "max_tree_copies", "threads", "record_rays", "batched",
              "guiding_adjoint", "data_passes", "adaptive_threshold", "adaptive_min_samples", "mist_start",
              "mist_depth", "mist_falloff", "pixel_estimate_refresh"}
# A value different from the default for each setting (valid, so the session can start).
CHANGED = {"samples": 12, "seed": 9, "sample_offset": 64, "max_depth": 7, "max_transparent_bounces": 3,
           "roulette": "classic", "rr_min_depth": 2,
           "pixel_filter": "blackman_harris", "sample_pattern": "sobol", "filter_width": 2.0,
           "transparent_background": True,
           "time_limit": 100.0, "max_pass_samples": 4, "adaptive_threshold": 0.05, "adaptive_min_samples": 8,
           "cache_resolution": 9, "cache_directions": 4,
           "cache_min_samples": 8, "cache_max_megabytes": 64.0, "cache_max_relative_error": 0.5,
           "training_fraction": 0.5, "pixel_estimate_radius": 2, "pixel_estimate_floor": 0.1,
           "pixel_estimate_refresh": 0.0,
           "min_indirect_share": 0.5, "cache_poison": "scale", "cache_poison_scale": 3.0,
           "window_width": 9.0, "min_survival": 0.1, "max_split": 4.0, "max_tree_copies": 10, "threads": 1,
           "record_rays": 10, "batched": False, "data_passes": ["depth"], "mist_start": 1.0, "mist_depth": 2.0,
           "mist_falloff": 1.0,
           "guiding": True, "guiding_fraction": 0.3,
           "guiding_learn_fraction": 0.25,
           "guiding_poison": True, "guiding_adjoint": True}


def settings_fields():
    """The settable fields: read-only properties (survival_floor) are derived from them."""
    s = core.RenderSettings()
    names = []
    for n in dir(s):
        if n.startswith("_") or callable(getattr(s, n)):
            continue
        try:
            setattr(s, n, getattr(s, n))
        except AttributeError:
            continue
        names.append(n)
    return sorted(names)


def test_every_setting_has_a_changed_value_here():
    assert sorted(CHANGED) == settings_fields()


@pytest.fixture(scope="module")
def trained():
    scene, camera = to_core(cornell_box.build(), 12, 12)
    base = dict(samples=8, roulette="adrrs", seed=1, max_depth=8, min_indirect_share=0.0)
    session = core.RenderSession(scene, camera, make_settings(**base))
    session.start()
    session.wait()
    assert session.trained() is not None
    return scene, camera, base, session.trained()


@pytest.mark.parametrize("field", sorted(CHANGED))
def test_a_changed_setting_refuses_prior_training_unless_it_may_differ(trained, field):
    scene, camera, base, prior = trained
    assert base.get(field) != CHANGED[field]
    settings = make_settings(**{**base, field: CHANGED[field]})
    reason = prior.mismatch(scene, camera, settings)
    if field in MAY_DIFFER:
        assert reason == "", (field, reason)
    else:
        assert reason == "settings other than the weight window changed", (field, reason)
