#include "tessera/agent/pipe_probe.hpp"

#include <EGL/egl.h>
#include <GL/osmesa.h>

#include <exception>

#include "tessera/render/context.hpp"

namespace tessera::agent {
namespace {

constexpr unsigned gl_renderer = 0x1F01;  // GL_RENDERER
constexpr unsigned gl_version = 0x1F02;   // GL_VERSION
using GetString = const unsigned char* (*)(unsigned);

// glGetString through the backend's own loader: the process's gl* symbols
// are OSMesa's (see tessera_render), which answer only for OSMesa contexts.
GetString get_string(render::Backend backend) {
    if (backend == render::Backend::osmesa) {
        return reinterpret_cast<GetString>(OSMesaGetProcAddress("glGetString"));
    }
    return reinterpret_cast<GetString>(eglGetProcAddress("glGetString"));
}

std::string text(GetString get, unsigned name) {
    const unsigned char* value = get(name);
    return value ? reinterpret_cast<const char*>(value) : std::string();
}

}  // namespace

std::optional<std::string> probe(PipeOffer& offer) {
    try {
        const render::Backend backend = render::parse_backend(offer.backend);
        if (backend == render::Backend::glfw) {
            return "glfw pipes are not probed: probing would open a window";
        }
        if (backend == render::Backend::synthetic) {
            // Nothing to probe: the pipe draws on the CPU, without GL.
            offer.gl_version.clear();
            offer.gl_renderer = "synthetic";
            return std::nullopt;
        }
        auto context = render::create_context(backend, 16, 16, "tessera probe");
        context->make_current();
        const GetString get = get_string(backend);
        if (!get) {
            context->release();
            return "probe: no glGetString for the " + offer.backend + " backend";
        }
        offer.gl_version = text(get, gl_version);
        offer.gl_renderer = text(get, gl_renderer);
        context->release();
        return std::nullopt;
    } catch (const std::exception& e) {
        return std::string("probe: ") + e.what();
    }
}

std::optional<std::string> probe(std::vector<PipeOffer>& offers) {
    if (offers.empty()) return std::nullopt;
    auto why = probe(offers.front());
    for (auto& offer : offers) {
        if (offer.backend != offers.front().backend) {
            why = probe(offer);
            continue;
        }
        offer.gl_version = offers.front().gl_version;
        offer.gl_renderer = offers.front().gl_renderer;
    }
    return why;
}

}  // namespace tessera::agent
