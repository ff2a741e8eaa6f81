"""What the Properties editor shows for an engine, without a window: which panels poll true for it
(``panels_for``), and what each ADRRS panel's draw() puts in its layout (``draw_adrrs_panels``), by
calling draw() with a recording stand-in for ``UILayout``.

The stand-in checks what Blender would check: every ``prop()`` names a property the data really has (a
typo there leaves a hole in the panel and an error on stderr). Anything a panel calls that the stand-in
does not know fails loudly, so a new kind of widget gets recorded here rather than skipped."""
from types import SimpleNamespace

import bpy


def panels_for(engine: str) -> dict:
    """{bl_context: [panel class names]} of the Properties panels that list `engine` as compatible."""
    out = {}
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if isinstance(engines, set) and engine in engines and getattr(panel, "bl_space_type", "") == "PROPERTIES":
            out.setdefault(getattr(panel, "bl_context", ""), []).append(panel.__name__)
    return {k: sorted(v) for k, v in out.items()}


class RecordingLayout:
    """Records prop/label/operator calls; sub-layouts record into the same list."""
    _SUBLAYOUTS = ("row", "column", "box", "split", "column_flow", "grid_flow")

    def __init__(self, items):
        self._items = items
        self.use_property_split = False
        self.use_property_decorate = True
        self.active = True
        self.enabled = True
        self.alignment = "EXPAND"
        self.scale_x = self.scale_y = 1.0

    def __getattr__(self, name):
        if name in self._SUBLAYOUTS:
            return self._sublayout
        raise AttributeError(f"the recording layout does not know UILayout.{name}(): add it to the probe")

    def _sublayout(self, *args, **kwargs):
        child = RecordingLayout(self._items)  # inherits the split layout, as Blender's sub-layouts do
        child.use_property_split, child.use_property_decorate = self.use_property_split, self.use_property_decorate
        return child

    def prop(self, data, prop, text=None, **kwargs):
        rna = data.bl_rna.properties.get(prop)
        if rna is None:
            raise AttributeError(f"{type(data).__name__} has no property '{prop}' (the panel would show an error)")
        self._items.append({"kind": "prop", "data": type(data).__name__, "property": prop,
                            "label": rna.name if text is None else text, "split": self.use_property_split})

    def label(self, text="", **kwargs):
        self._items.append({"kind": "label", "label": text})

    def operator(self, idname, text=None, **kwargs):
        self._items.append({"kind": "operator", "operator": idname, "label": text})
        return SimpleNamespace()

    def separator(self, **kwargs):
        pass


def adrrs_panels():
    return [p for p in bpy.types.Panel.__subclasses__() if p.__name__.startswith("ADRRS_PT_")]


def draw_adrrs_panels(context) -> dict:
    """{panel class name: recorded items} for every ADRRS panel whose poll() is true in this context."""
    out = {}
    for panel in sorted(adrrs_panels(), key=lambda p: p.__name__):
        if not panel.poll(context):
            continue
        items = []
        panel.draw(SimpleNamespace(layout=RecordingLayout(items)), context)
        out[panel.__name__] = items
    return out
