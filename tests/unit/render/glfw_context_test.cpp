#include <GL/gl.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "tessera/render/context.hpp"

namespace tessera::render {
namespace {

// Needs an X display: run under Xvfb (`xvfb-run -a ctest -L render`).
TEST(GlfwContextTest, OpensAnOnScreenWindowWithACoreContext) {
    if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY; run under xvfb-run";
    auto context = create_context(Backend::glfw, 64, 48, "tessera test");
    context->make_current();
    ASSERT_TRUE(context->is_current());
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    ASSERT_NE(version, nullptr);
    EXPECT_GE(std::atof(version), 3.2) << version;
    glClearColor(0, 1, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    context->present();
    context->release();
    EXPECT_FALSE(context->is_current());
}

}  // namespace
}  // namespace tessera::render
