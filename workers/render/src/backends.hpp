// The backend constructors behind create_context; one file each.
#pragma once

#include <memory>
#include <string>

#include "tessera/render/context.hpp"

namespace tessera::render {

std::unique_ptr<Context> create_egl_context(int width, int height);
std::unique_ptr<Context> create_osmesa_context(int width, int height);
std::unique_ptr<Context> create_glfw_context(int width, int height, const std::string& title);

}  // namespace tessera::render
