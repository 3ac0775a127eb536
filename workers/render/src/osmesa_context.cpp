// OSMesa: Mesa rendering into a buffer in our memory.
#include <GL/osmesa.h>

#include <stdexcept>
#include <vector>

#include "backends.hpp"

namespace tessera::render {
namespace {

class OsmesaContext final : public Context {
public:
    OsmesaContext(int width, int height)
        : Context(width, height), buffer_(static_cast<std::size_t>(width) * height * 4) {
        // VTK 9.1 needs OpenGL 3.2 core.
        const int attributes[] = {OSMESA_FORMAT,
                                  OSMESA_RGBA,
                                  OSMESA_DEPTH_BITS,
                                  24,
                                  OSMESA_STENCIL_BITS,
                                  0,
                                  OSMESA_ACCUM_BITS,
                                  0,
                                  OSMESA_PROFILE,
                                  OSMESA_CORE_PROFILE,
                                  OSMESA_CONTEXT_MAJOR_VERSION,
                                  3,
                                  OSMESA_CONTEXT_MINOR_VERSION,
                                  2,
                                  0};
        context_ = OSMesaCreateContextAttribs(attributes, nullptr);
        if (!context_) {
            throw std::runtime_error(
                "osmesa backend: OSMesaCreateContextAttribs(RGBA, depth 24, OpenGL 3.2 core) "
                "failed");
        }
    }

    // The context is released before buffer_ goes: a current OSMesa context
    // keeps writing to the buffer it was made current with.
    ~OsmesaContext() override {
        if (is_current()) release();
        OSMesaDestroyContext(context_);
    }

    void make_current() override {
        if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width(), height())) {
            throw std::runtime_error("osmesa backend: OSMesaMakeCurrent failed");
        }
    }
    void release() override { OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0); }
    bool is_current() const override { return OSMesaGetCurrentContext() == context_; }
    void present() override {}
    Backend backend() const override { return Backend::osmesa; }

private:
    std::vector<unsigned char> buffer_;
    OSMesaContext context_ = nullptr;
};

}  // namespace

std::unique_ptr<Context> create_osmesa_context(int width, int height) {
    return std::make_unique<OsmesaContext>(width, height);
}

}  // namespace tessera::render
