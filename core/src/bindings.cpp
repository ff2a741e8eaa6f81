// Python boundary (nanobind), the module that wires the binding files together (python/*_v.cpp, one
// concept each). Arrays come in as numpy arrays and are checked there, with errors that name the argument
// and the problem; C++ exceptions become Python exceptions (invalid_argument -> ValueError,
// runtime_error -> RuntimeError), never a crash. Long calls release the GIL.
#include "python/convert.h"

#include "embree_adapter.h"

using namespace adrrs;
using namespace adrrs::python;

NB_MODULE(_core, m) {
    m.doc() = "ADRRS render core: Embree 4 path tracer (see adrrs_core for the documented Python API)";

    m.def("load_embree", &load_embree, nb::arg("library_path"),
          "Load Embree 4 from the given shared library (once per process). Returns a version description.");
    m.attr("MAX_LOBES") = Bsdf::kMaxLobes;  // what one material may expand into
    {
        nb::dict lobes;  // closure type -> the lobes it expands into (a Principled BSDF uses 4)
        for (const auto& [name, type] : kClosureTypes) {
            ClosureSpec c;
            c.type = type;
            lobes[name] = c.max_lobes();
        }
        m.attr("CLOSURE_LOBES") = lobes;
    }
    m.def(
        "closure_lobes", [](nb::handle closure) { return read_closure(closure, 0).max_lobes(); }, nb::arg("closure"),
        "The lobes one closure dict (add_material's) expands into, its parameters included (a coat adds one).");
    m.def(
        "constant_graph_value",
        [](nb::handle nodes) {
            try {
                const ShaderGraph graph(read_graph(nodes), 0);
                if (!graph.constant())
                    throw std::invalid_argument("the graph reads coordinates, an image or the object: not a constant");
                const Color c = graph.eval(ShadingPoint{}, {});
                return std::make_tuple(c.r, c.g, c.b);
            } catch (const std::invalid_argument& e) {
                throw nb::value_error(e.what());
            }
        },
        nb::arg("nodes"),
        "The value of a shader graph (add_graph's nodes) that reads no coordinates, image or object: what a "
        "Blender lamp's Emission nodes multiply its colour by (a lamp has no surface for them to vary over).");
    {
        nb::dict passes;  // data pass name -> channels (RenderSettings.data_passes, RenderSession.data_pass)
        for (int p = 0; p < kDataPassCount; ++p) passes[kDataPassNames[p]] = kDataPassChannels[p];
        m.attr("DATA_PASSES") = passes;
    }
    m.def(
        "session_counts",
        [] {
            nb::dict d;
            d["alive"] = RenderSession::sessions_alive();
            d["running"] = RenderSession::sessions_running();
            return d;
        },
        "RenderSessions of this process that exist ('alive') and whose render threads run ('running').");

    bind_scene(m);
    bind_camera_and_settings(m);
    bind_session(m);
    nb::module_ testing = m.def_submodule("testing", "Test hooks: sampling routines and formulas, called directly.");
    bind_testing(testing);
}
