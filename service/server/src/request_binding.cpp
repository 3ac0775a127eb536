#include "request_binding.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <regex>

#include "tessera/core/json_limits.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace pb = google::protobuf;
using json = nlohmann::json;
namespace {

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

std::string percent_decoded(std::string_view text, bool plus_is_space) {
    std::string out;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '%' && i + 2 < text.size() && hex_value(text[i + 1]) >= 0 &&
            hex_value(text[i + 2]) >= 0) {
            out += char(hex_value(text[i + 1]) * 16 + hex_value(text[i + 2]));
            i += 2;
        } else if (text[i] == '%') {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("target: a '%' at {} not followed by two hex digits", i));
        } else {
            out += plus_is_space && text[i] == '+' ? ' ' : text[i];
        }
    }
    return out;
}

std::vector<std::string> segments(const std::string& path) {
    std::vector<std::string> out;
    std::size_t start = 1;
    while (start <= path.size()) {
        const auto slash = path.find('/', start);
        out.push_back(
            path.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
        if (slash == std::string::npos) break;
        start = slash + 1;
    }
    return out;
}

const pb::FieldDescriptor* field_named(const pb::Descriptor* type, const std::string& name) {
    if (const auto* f = type->FindFieldByName(name)) return f;
    for (int i = 0; i < type->field_count(); ++i) {
        if (type->field(i)->json_name() == name) return type->field(i);
    }
    return nullptr;
}

// Unknown fields named with their path ("position.w"), before protobuf's
// parser, whose message does not name the path.
void check_fields(const json& value, const pb::Descriptor* type, const std::string& path) {
    if (!value.is_object()) return;  // protobuf's parser names the wrong type
    for (const auto& [key, item] : value.items()) {
        const std::string where = path.empty() ? key : path + "." + key;
        const auto* field = field_named(type, key);
        if (!field) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("{}: unknown field of {}", where, type->name()), where);
        }
        if (field->type() != pb::FieldDescriptor::TYPE_MESSAGE || field->is_map()) continue;
        if (field->is_repeated() && item.is_array()) {
            for (std::size_t i = 0; i < item.size(); ++i) {
                check_fields(item[i], field->message_type(), fmt::format("{}[{}]", where, i));
            }
        } else {
            check_fields(item, field->message_type(), where);
        }
    }
}

// The leading field name of one of protobuf's parse errors, when it names
// one of the request's fields.
std::string field_of(const std::string& error, const pb::Descriptor* type) {
    static const std::regex name(R"(([A-Za-z_][A-Za-z0-9_]*))");
    std::smatch m;
    for (auto it = std::sregex_iterator(error.begin(), error.end(), name);
         it != std::sregex_iterator(); ++it) {
        if (const auto* field = field_named(type, it->str())) return field->name();
    }
    return {};
}

}  // namespace

Target parse_target(const std::string& target) {
    Target out;
    const auto question = target.find('?');
    out.path = percent_decoded(std::string_view(target).substr(0, question), false);
    if (question == std::string::npos) return out;
    std::string_view rest = std::string_view(target).substr(question + 1);
    while (!rest.empty()) {
        const auto amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        if (!pair.empty()) {
            const auto eq = pair.find('=');
            out.query.emplace_back(percent_decoded(pair.substr(0, eq), true),
                                   eq == std::string_view::npos
                                       ? std::string()
                                       : percent_decoded(pair.substr(eq + 1), true));
        }
        if (amp == std::string_view::npos) break;
        rest.remove_prefix(amp + 1);
    }
    return out;
}

std::optional<std::map<std::string, std::string>> match(const std::string& pattern,
                                                        const std::string& path) {
    if (path.empty() || path[0] != '/') return std::nullopt;
    const auto want = segments(pattern);
    const auto got = segments(path);
    if (want.size() != got.size()) return std::nullopt;
    std::map<std::string, std::string> params;
    for (std::size_t i = 0; i < want.size(); ++i) {
        if (want[i].size() > 2 && want[i].front() == '{' && want[i].back() == '}') {
            if (got[i].empty()) return std::nullopt;
            params[want[i].substr(1, want[i].size() - 2)] = got[i];
        } else if (want[i] != got[i]) {
            return std::nullopt;
        }
    }
    return params;
}

void fill_request(pb::Message& request, const std::string& body,
                  const std::map<std::string, std::string>& params,
                  const std::vector<std::pair<std::string, std::string>>& query) {
    const pb::Descriptor* type = request.GetDescriptor();
    json fields = json::object();
    if (body.find_first_not_of(" \t\r\n") != std::string::npos) {
        try {
            core::check_json_depth(body, core::max_json_depth, "body");
        } catch (const std::invalid_argument& e) {
            throw ApiError(ApiCode::invalid_argument, e.what());
        }
        try {
            fields = json::parse(body);
        } catch (const json::parse_error& e) {
            throw ApiError(ApiCode::invalid_argument, fmt::format("body: not JSON: {}", e.what()));
        }
        if (!fields.is_object()) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("body: a JSON {}, expected an object", fields.type_name()));
        }
    }
    check_fields(fields, type, "");
    // Where each field came from: a field given twice (the path's id again
    // in the query or the body, a query parameter repeated) is refused, not
    // silently overridden by one of them.
    std::map<std::string, std::string> given;
    for (const auto& [key, value] : fields.items()) {
        if (const auto* field = field_named(type, key)) given[field->name()] = "the body";
    }
    auto set = [&](const std::string& key, const std::string& text, const char* where) {
        const auto* field = field_named(type, key);
        if (!field || field->is_repeated() || field->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("{}: unknown {} parameter of {}", key, where, type->name()),
                           key);
        }
        const auto [before, first] = given.emplace(field->name(), fmt::format("the {}", where));
        if (!first) {
            throw ApiError(
                ApiCode::invalid_argument,
                fmt::format("{}: given in {} and again in the {}", key, before->second, where),
                key);
        }
        if (field->type() == pb::FieldDescriptor::TYPE_BOOL &&
            (text == "true" || text == "false")) {
            fields[field->name()] = text == "true";
        } else {
            // Protobuf's JSON mapping takes numbers as strings too.
            fields[field->name()] = text;
        }
    };
    for (const auto& [key, text] : query) set(key, text, "query");
    for (const auto& [key, text] : params) set(key, text, "path");
    pb::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    const auto status = pb::util::JsonStringToMessage(fields.dump(), &request, options);
    if (!status.ok()) {
        const std::string message(status.message());
        throw ApiError(ApiCode::invalid_argument, fmt::format("{}: {}", type->name(), message),
                       field_of(message, type));
    }
}

std::string to_json(const pb::Message& message) {
    pb::util::JsonPrintOptions options;
    options.always_print_primitive_fields = true;
    options.preserve_proto_field_names = true;
    std::string out;
    const auto status = pb::util::MessageToJsonString(message, &out, options);
    if (!status.ok()) {
        throw ApiError(ApiCode::internal,
                       fmt::format("{}: cannot print as JSON: {}", message.GetTypeName(),
                                   std::string(status.message())));
    }
    return out;
}

std::string bearer_token(const std::string& authorization) {
    if (authorization.empty()) {
        throw ApiError(ApiCode::unauthenticated,
                       "Authorization: expected \"Bearer <api_key>\"; none came");
    }
    const std::string scheme = "Bearer ";
    if (authorization.size() <= scheme.size() ||
        !std::equal(scheme.begin(), scheme.end(), authorization.begin(), [](char a, char b) {
            return std::tolower(static_cast<unsigned char>(a)) ==
                   std::tolower(static_cast<unsigned char>(b));
        })) {
        throw ApiError(ApiCode::unauthenticated, "Authorization: expected \"Bearer <api_key>\"");
    }
    return authorization.substr(scheme.size());
}

}  // namespace tessera::server
