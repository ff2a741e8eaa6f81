"""Which Properties-editor panels an engine shows (their poll through COMPAT_ENGINES), by context."""
import bpy


def panels_for(engine: str) -> dict:
    out = {}
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if isinstance(engines, set) and engine in engines and getattr(panel, "bl_space_type", "") == "PROPERTIES":
            out.setdefault(getattr(panel, "bl_context", ""), []).append(panel.__name__)
    return {k: sorted(v) for k, v in out.items()}
