#include "tessera/render/context.hpp"

#include <stdexcept>
#include <string>

#include "backends.hpp"

namespace tessera::render {

Backend parse_backend(std::string_view name) {
    if (name == "egl") return Backend::egl;
    if (name == "osmesa") return Backend::osmesa;
    if (name == "glfw") return Backend::glfw;
    if (name == "synthetic") return Backend::synthetic;
    throw std::invalid_argument("backend: got \"" + std::string(name) +
                                "\", expected egl, osmesa, glfw or synthetic");
}

std::string_view to_string(Backend backend) {
    switch (backend) {
        case Backend::egl:
            return "egl";
        case Backend::osmesa:
            return "osmesa";
        case Backend::glfw:
            return "glfw";
        case Backend::synthetic:
            return "synthetic";
    }
    return "unknown";
}

std::unique_ptr<Context> create_context(Backend backend, int width, int height,
                                        const std::string& title) {
    if (width <= 0 || height <= 0) {
        throw std::invalid_argument("create_context: window size " + std::to_string(width) + "x" +
                                    std::to_string(height) + " must be positive");
    }
    switch (backend) {
        case Backend::egl:
            return create_egl_context(width, height);
        case Backend::osmesa:
            return create_osmesa_context(width, height);
        case Backend::glfw:
            return create_glfw_context(width, height, title);
        case Backend::synthetic:
            throw std::invalid_argument(
                "create_context: the synthetic backend has no GL context; its windows draw on "
                "the CPU");
    }
    throw std::invalid_argument("create_context: unknown backend");
}

}  // namespace tessera::render
