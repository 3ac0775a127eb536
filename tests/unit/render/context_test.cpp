#include "tessera/render/context.hpp"

#include <GL/gl.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

namespace tessera::render {
namespace {

TEST(ContextTest, ParsesBackendNamesAndRejectsOthersByName) {
    EXPECT_EQ(parse_backend("egl"), Backend::egl);
    EXPECT_EQ(parse_backend("osmesa"), Backend::osmesa);
    EXPECT_EQ(parse_backend("glfw"), Backend::glfw);
    try {
        parse_backend("vulkan");
        FAIL() << "vulkan accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()),
                  "backend: got \"vulkan\", expected egl, osmesa, glfw or synthetic");
    }
}

TEST(ContextTest, RefusesAnEmptyWindow) {
    EXPECT_THROW(create_context(Backend::egl, 0, 16, "empty"), std::invalid_argument);
}

// The offscreen backends must give the OpenGL 3.2 core context VTK needs,
// current on the thread that asked and on no other.
class OffscreenContextTest : public testing::TestWithParam<Backend> {};

TEST_P(OffscreenContextTest, GivesACoreContextCurrentOnlyOnItsThread) {
    auto context = create_context(GetParam(), 32, 16, "test");
    EXPECT_EQ(context->backend(), GetParam());
    EXPECT_FALSE(context->is_current());
    context->make_current();
    EXPECT_TRUE(context->is_current());
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    ASSERT_NE(version, nullptr);
    EXPECT_GE(std::atof(version), 3.2) << version;
    bool current_elsewhere = true;
    std::thread([&] { current_elsewhere = context->is_current(); }).join();
    EXPECT_FALSE(current_elsewhere);
    context->release();
    EXPECT_FALSE(context->is_current());
}

INSTANTIATE_TEST_SUITE_P(Backends, OffscreenContextTest,
                         testing::Values(Backend::egl, Backend::osmesa),
                         [](const auto& param_info) {
                             return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace tessera::render
