// Replacements for two entry points that VTK reaches through GLEW, compiled
// into every executable that links tessera_render (see CMakeLists.txt): the
// dynamic linker resolves VTK's and GLEW's references to the executable's
// definitions first, and the originals are reached with RTLD_NEXT.
//
// Why: Debian builds GLEW for GLX. glewInit is glewContextInit (every GL
// function pointer) followed by glxewInit (GLX extensions). Under EGL or
// OSMesa there is no GLX display, so the second part fails, with
// GLEW_ERROR_NO_GLX_DISPLAY, or with GLEW_ERROR_GLX_VERSION_11_ONLY where
// glvnd hands out no GLX entry points without an X display (Debian 12), and
// VTK reports "GLEW could not be initialized" on every render. The GL
// functions are loaded by then, so those two codes mean success for us. And GLEW loads its pointers
// with glXGetProcAddressARB, whose glvnd stubs dispatch to GLX/EGL contexts only; while an OSMesa
// context is current they must come from OSMesa instead.
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

namespace {

constexpr unsigned glew_ok = 0;
constexpr unsigned glew_error_glx_version_11_only = 3;
constexpr unsigned glew_error_no_glx_display = 4;

using GlewInit = unsigned (*)();
using GetProcAddress = void (*(*)(const unsigned char*))();

template <typename F>
F next_symbol(const char* name) {
    auto f = reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
    if (!f) {
        // Nothing to fall back to: every later GL call would be a null call.
        std::fprintf(stderr, "tessera: %s not found after the executable: %s\n", name, dlerror());
        std::abort();
    }
    return f;
}

void (*proc_address(const unsigned char* name, GetProcAddress next))() {
    if (OSMesaGetCurrentContext() != nullptr) {
        return OSMesaGetProcAddress(reinterpret_cast<const char*>(name));
    }
    return next(name);
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) unsigned glewInit() {
    static const GlewInit next = next_symbol<GlewInit>("glewInit");
    const unsigned result = next();
    const bool only_glx_failed =
        result == glew_error_no_glx_display || result == glew_error_glx_version_11_only;
    return only_glx_failed ? glew_ok : result;
}

__attribute__((visibility("default"))) void (*glXGetProcAddressARB(const unsigned char* name))() {
    static const GetProcAddress next = next_symbol<GetProcAddress>("glXGetProcAddressARB");
    return proc_address(name, next);
}

__attribute__((visibility("default"))) void (*glXGetProcAddress(const unsigned char* name))() {
    static const GetProcAddress next = next_symbol<GetProcAddress>("glXGetProcAddress");
    return proc_address(name, next);
}

}  // extern "C"
