// Walking a scene file's JSON: each field by its path, with errors that
// name the file, the path and what was expected. For scene.cpp and
// scene_effects.cpp only.
#pragma once

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/render/scene.hpp"

namespace tessera::render::scene_json {

using nlohmann::json;

// How much of a value an error shows: enough to recognise it, never a whole
// array of a million points.
inline std::string shown(const json& value) {
    constexpr std::size_t max_shown = 200;
    std::string text = value.dump();
    if (text.size() > max_shown) {
        text = text.substr(0, max_shown) + "... (" + std::to_string(text.size()) + " bytes)";
    }
    return text;
}

[[noreturn]] inline void fail_in(const std::string& file, const std::string& field,
                                 const std::string& expected, const json& got) {
    throw SceneError(file + ": " + (field.empty() ? "(top level)" : field) + ": " + expected +
                     ", got " + shown(got));
}

// Walks one JSON object, remembering the field path for error messages and
// refusing keys it was not asked about, so a typo is an error, not a default.
class Fields {
public:
    Fields(const json& object, std::string path, const std::string& file)
        : object_(object), path_(std::move(path)), file_(file) {
        if (!object_.is_object()) fail(path_, "expected an object", object_);
    }

    [[noreturn]] void fail(const std::string& field, const std::string& expected,
                           const json& got) const {
        fail_with(field, expected, shown(got));
    }

    [[noreturn]] void fail_with(const std::string& field, const std::string& expected,
                                const std::string& got) const {
        throw SceneError(file_ + ": " + (field.empty() ? "(top level)" : field) + ": " + expected +
                         ", got " + got);
    }

    std::string field(std::string_view key) const {
        return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
    }

    const json* find(std::string_view key) {
        seen_.emplace_back(key);
        auto it = object_.find(std::string(key));
        return it == object_.end() ? nullptr : &*it;
    }

    std::string string(std::string_view key, std::string fallback) {
        const json* v = find(key);
        if (!v) return fallback;
        if (!v->is_string()) fail(field(key), "expected a string", *v);
        return v->get<std::string>();
    }

    double number(std::string_view key, double fallback, double min, double max) {
        const json* v = find(key);
        if (!v) return fallback;
        if (!v->is_number() || v->get<double>() < min || v->get<double>() > max) {
            std::ostringstream expected;
            expected << "expected a number in [" << min << ", " << max << "]";
            fail(field(key), expected.str(), *v);
        }
        return v->get<double>();
    }

    long long positive_integer(std::string_view key, long long fallback) {
        const json* v = find(key);
        if (!v) return fallback;
        if (!v->is_number_integer() || v->get<long long>() <= 0) {
            fail(field(key), "expected a positive integer", *v);
        }
        return v->get<long long>();
    }

    int integer(std::string_view key, int fallback, int min, int max) {
        const json* v = find(key);
        if (!v) return fallback;
        if (!v->is_number_integer() || v->get<long long>() < min || v->get<long long>() > max) {
            fail(
                field(key),
                "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]",
                *v);
        }
        return int(v->get<long long>());
    }

    bool boolean(std::string_view key, bool fallback) {
        const json* v = find(key);
        if (!v) return fallback;
        if (!v->is_boolean()) fail(field(key), "expected true or false", *v);
        return v->get<bool>();
    }

    template <std::size_t N>
    std::array<double, N> numbers(const json& v, const std::string& where, double min,
                                  double max) const {
        if (!v.is_array() || v.size() != N) {
            fail(where, "expected an array of " + std::to_string(N) + " numbers", v);
        }
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) {
            if (!v[i].is_number() || v[i].get<double>() < min || v[i].get<double>() > max) {
                std::ostringstream expected;
                expected << "expected " << N << " numbers in [" << min << ", " << max << "]";
                fail(where, expected.str(), v);
            }
            out[i] = v[i].get<double>();
        }
        return out;
    }

    template <std::size_t N>
    std::array<double, N> numbers(std::string_view key, std::array<double, N> fallback,
                                  double min = -1e300, double max = 1e300) {
        const json* v = find(key);
        return v ? numbers<N>(*v, field(key), min, max) : fallback;
    }

    core::Vec3 vec3(std::string_view key, core::Vec3 fallback) {
        const json* v = find(key);
        if (!v) return fallback;
        auto a = numbers<3>(*v, field(key), -1e300, 1e300);
        return {a[0], a[1], a[2]};
    }

    template <typename E>
    E choice(std::string_view key, E fallback,
             std::initializer_list<std::pair<std::string_view, E>> names) {
        const json* v = find(key);
        if (!v) return fallback;
        return choice_of(*v, field(key), names);
    }

    template <typename E>
    E choice_of(const json& v, const std::string& where,
                std::initializer_list<std::pair<std::string_view, E>> names) const {
        std::string expected = "expected one of";
        for (const auto& [name, value] : names) {
            if (v.is_string() && v.get<std::string>() == name) return value;
            expected += std::string(" ") + std::string(name);
        }
        fail(where, expected, v);
    }

    // An array of at most `max_items`, its size checked before any item.
    const json* array(std::string_view key, std::size_t max_items) {
        const json* v = find(key);
        if (v && !v->is_array()) fail(field(key), "expected an array", *v);
        if (v && v->size() > max_items) {
            fail_with(field(key), "expected at most " + std::to_string(max_items) + " items",
                      std::to_string(v->size()));
        }
        return v;
    }

    // Call last: every key present must have been asked for.
    void finish() const {
        for (const auto& [key, value] : object_.items()) {
            bool known = false;
            for (const auto& s : seen_) known = known || s == key;
            if (!known) {
                std::string expected = "unknown field; expected one of";
                for (const auto& s : seen_) expected += " " + s;
                fail(field(key), expected, value);
            }
        }
    }

    const std::string& file() const { return file_; }

private:
    const json& object_;
    std::string path_;
    const std::string& file_;
    std::vector<std::string> seen_;
};

inline std::string item(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
}

}  // namespace tessera::render::scene_json
