#pragma once
// meta.json <-> dtof::capture_meta (capture-format.md, version 1).
//
// Reading is strict: a missing required key, a wrong type, a number that is
// not finite, a value outside its domain, or a combination the layout does
// not allow is a problem naming the key ("subframes[2].plane") and what was
// expected. Problems are either thrown (the first, as io_error) or collected
// (validation). Unknown keys are not problems: the top-level ones are handed
// back in `extra` so that a rewrite can keep them; unknown keys inside nested
// objects are ignored.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "../core/capture.hpp"
#include "../layout/registry.hpp"
#include "error.hpp"

namespace dtof::io {

inline constexpr std::string_view capture_format_name = "dtof-capture";
inline constexpr int capture_format_version = 1;

/// Problems found while reading a capture: thrown one at a time or collected.
class problem_list {
  public:
    /// `source` prefixes every message (usually the file path).
    problem_list(std::string source, bool collect)
        : source_(std::move(source)), collect_(collect) {}

    /// A problem with `key` (a JSON path such as "subframes[1].plane"; empty for
    /// the document itself): `what` says what is wrong and what was expected.
    void add(const std::string& key, const std::string& what) {
        report(source_ + ": " + (key.empty() ? std::string() : "\"" + key + "\" ") + what);
    }
    /// A problem whose message already names its file.
    void report(const std::string& message) {
        if (!collect_) throw io_error(message);
        list_.push_back(message);
    }
    bool empty() const { return list_.empty(); }
    const std::vector<std::string>& list() const { return list_; }
    const std::string& source() const { return source_; }

  private:
    std::string source_;
    bool collect_;
    std::vector<std::string> list_;
};

namespace detail {

/// Arrays and objects nested deeper than this are refused (meta.json needs 3
/// levels); it bounds every recursion over a parsed document, nlohmann's
/// copy and dump included.
inline constexpr std::size_t max_json_depth = 64;

/// A scalar as compact JSON; invalid UTF-8 is replaced, never thrown on.
inline std::string dump_scalar(const nlohmann::json& v) {
    return v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// Compact JSON of `v` until `out` is longer than `budget`. Each level writes
/// a bracket before descending, so the recursion is at most `budget` deep
/// whatever the nesting of `v`.
inline void brief_into(const nlohmann::json& v, std::string& out, std::size_t budget) {
    if (out.size() > budget) return;
    if (v.is_array()) {
        out += '[';
        bool first = true;
        for (const auto& e : v) {
            if (out.size() > budget) return;
            if (!first) out += ',';
            first = false;
            brief_into(e, out, budget);
        }
        out += ']';
    } else if (v.is_object()) {
        out += '{';
        bool first = true;
        for (const auto& [k, e] : v.items()) {
            if (out.size() > budget) return;
            if (!first) out += ',';
            first = false;
            out += dump_scalar(nlohmann::json(k)) + ':';
            brief_into(e, out, budget);
        }
        out += '}';
    } else {
        out += dump_scalar(v);
    }
}

/// The start of `v` as compact JSON, for messages: at most 48 characters.
inline std::string brief(const nlohmann::json& v) {
    std::string s;
    brief_into(v, s, 48);
    if (s.size() > 48) s = s.substr(0, 45) + "...";
    return s;
}

/// A string as a JSON literal (quoted, control characters escaped), shortened for messages.
inline std::string json_quoted(const std::string& s) {
    return brief(nlohmann::json(s));
}

/// Whether the arrays and objects of `v` nest deeper than `limit` (iterative:
/// safe on any document).
inline bool nested_deeper_than(const nlohmann::json& v, std::size_t limit) {
    std::vector<std::pair<const nlohmann::json*, std::size_t>> todo{{&v, 0}};
    while (!todo.empty()) {
        const auto [j, depth] = todo.back();
        todo.pop_back();
        if (!j->is_structured()) continue;
        if (depth + 1 > limit) return true;
        for (const auto& e : *j)
            todo.push_back({&e, depth + 1});
    }
    return false;
}

inline const char* json_kind(const nlohmann::json& v) {
    switch (v.type()) {
    case nlohmann::json::value_t::null:
        return "null";
    case nlohmann::json::value_t::boolean:
        return "a boolean";
    case nlohmann::json::value_t::string:
        return "a string";
    case nlohmann::json::value_t::array:
        return "an array";
    case nlohmann::json::value_t::object:
        return "an object";
    case nlohmann::json::value_t::number_float:
        return "a number";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
        return "an integer";
    default:
        return "an unsupported value";
    }
}

/// A literal that strict JSON forbids or that no double can hold, found before parsing.
struct nonfinite_literal {
    std::string key;   ///< JSON path of the value
    std::string token; ///< as written
    int line = 1;
};

/// A JSON string literal starting at s[i] (the opening quote): its text
/// (escapes not decoded beyond the escaped character itself) and the index of
/// the closing quote (s.size() if the text ends first).
inline std::size_t skip_json_string(std::string_view s, std::size_t i, std::string* text) {
    std::size_t j = i + 1;
    for (; j < s.size() && s[j] != '"'; ++j) {
        if (s[j] == '\\' && j + 1 < s.size()) ++j;
        if (text) *text += s[j];
    }
    return j;
}

/// Whether the string that closes at s[j] is an object key (a ':' follows).
inline bool followed_by_colon(std::string_view s, std::size_t j) {
    std::size_t k = j + 1;
    while (k < s.size() && std::isspace(static_cast<unsigned char>(s[k])))
        ++k;
    return k < s.size() && s[k] == ':';
}

/// Where JSON text nests arrays and objects deeper than `limit`.
struct deep_nesting {
    std::string key; ///< the top-level key whose value is too deep; empty for the document
    int line = 1;
};

/// Scans JSON text (before it is parsed, so that nothing recurses over it)
/// for nesting deeper than `limit`.
inline std::optional<deep_nesting> find_deep_nesting(std::string_view s, std::size_t limit) {
    std::vector<bool> stack; // true: an object
    std::string top_key;
    int line = 1;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if (c == '\n') {
            ++line;
        } else if (c == '"') {
            std::string str;
            const bool top = stack.size() == 1 && stack.back();
            const std::size_t j = skip_json_string(s, i, top ? &str : nullptr);
            if (top && followed_by_colon(s, j)) top_key = std::move(str);
            i = j;
        } else if (c == '{' || c == '[') {
            stack.push_back(c == '{');
            if (stack.size() > limit) return deep_nesting{stack.size() > 1 ? top_key : "", line};
        } else if (c == '}' || c == ']') {
            if (!stack.empty()) stack.pop_back();
        }
    }
    return std::nullopt;
}

/// For a decimal number token that std::from_chars finds out of range: true
/// if it is too large for a double, false if it is too close to zero (it
/// then reads as 0 or a subnormal, as in every JSON reader).
inline bool decimal_overflows(std::string_view tok) {
    const auto digit = [&](std::size_t k) {
        return k < tok.size() && std::isdigit(static_cast<unsigned char>(tok[k])) != 0;
    };
    std::size_t k = !tok.empty() && tok[0] == '-' ? 1 : 0;
    // The decimal exponent of the first significant digit, plus one.
    long long lead = 0;
    while (k < tok.size() && tok[k] == '0')
        ++k;
    for (; digit(k); ++k)
        ++lead;
    if (lead == 0 && k < tok.size() && tok[k] == '.')
        for (++k; k < tok.size() && tok[k] == '0'; ++k)
            --lead;
    long long ex = 0;
    if (const auto e = tok.find_first_of("eE"); e != std::string_view::npos) {
        std::size_t q = e + 1;
        const bool negative = q < tok.size() && tok[q] == '-';
        if (q < tok.size() && (tok[q] == '+' || tok[q] == '-')) ++q;
        // Saturate: beyond 10^9 the answer no longer depends on the digits.
        for (; digit(q); ++q)
            if (ex < 1'000'000'000) ex = ex * 10 + (tok[q] - '0');
        if (negative) ex = -ex;
    }
    return lead + ex > 0;
}

/// Scans JSON text for NaN / Infinity literals (which Python's json.dump
/// writes by default) and numbers that overflow a double, so that the error
/// names the key instead of a byte offset.
inline std::optional<nonfinite_literal> find_nonfinite_literal(std::string_view s) {
    struct frame {
        bool object;
        std::string key;
        int index;
    };
    std::vector<frame> stack;
    int line = 1;
    auto path = [&] {
        std::string p;
        for (const auto& f : stack) {
            if (f.object) {
                if (!p.empty()) p += '.';
                p += f.key;
            } else {
                p += "[" + std::to_string(f.index) + "]";
            }
        }
        return p;
    };
    auto is_ident = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if (c == '\n') {
            ++line;
        } else if (c == '"') {
            std::string str;
            const bool in_object = !stack.empty() && stack.back().object;
            const std::size_t j = skip_json_string(s, i, in_object ? &str : nullptr);
            if (in_object && followed_by_colon(s, j)) stack.back().key = std::move(str);
            i = j;
        } else if (c == '{' || c == '[') {
            stack.push_back({c == '{', "", 0});
        } else if (c == '}' || c == ']') {
            if (!stack.empty()) stack.pop_back();
        } else if (c == ',') {
            if (!stack.empty() && !stack.back().object) ++stack.back().index;
        } else if (is_ident(c) || (c == '-' && i + 1 < s.size() && is_ident(s[i + 1]))) {
            std::size_t j = i + (c == '-' ? 1 : 0);
            while (j < s.size() && is_ident(s[j]))
                ++j;
            const std::string_view tok = s.substr(i, j - i);
            for (std::string_view bad :
                 {"NaN", "nan", "Infinity", "-Infinity", "inf", "-inf", "Inf"})
                if (tok == bad) return nonfinite_literal{path(), std::string(tok), line};
            i = j - 1;
        } else if (c == '-' || std::isdigit(static_cast<unsigned char>(c))) {
            std::size_t j = i;
            while (j < s.size() && (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '-' ||
                                    s[j] == '+' || s[j] == '.' || s[j] == 'e' || s[j] == 'E'))
                ++j;
            const std::string_view tok = s.substr(i, j - i);
            double v = 0;
            const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
            if (r.ec == std::errc::result_out_of_range && decimal_overflows(tok))
                return nonfinite_literal{path(), std::string(tok), line};
            i = j - 1;
        }
    }
    return std::nullopt;
}

/// Strict typed access to the members of one JSON object, reporting problems.
class fields {
  public:
    fields(problem_list& p, const nlohmann::json& obj, std::string prefix)
        : p_(p), obj_(obj), prefix_(std::move(prefix)) {}

    std::string key(std::string_view k) const { return prefix_ + std::string(k); }

    const nlohmann::json* find(std::string_view k) const {
        const auto it = obj_.find(std::string(k));
        return it == obj_.end() ? nullptr : &*it;
    }

    const nlohmann::json* get(std::string_view k, bool required, const char* expected) const {
        const auto* v = find(k);
        if (!v && required) p_.add(key(k), std::string("is missing (expected ") + expected + ")");
        return v;
    }

    enum class sign { any, positive, non_negative };

    std::optional<double> number(std::string_view k, bool required, sign s = sign::any,
                                 const char* unit = "") const {
        const char* expected = s == sign::positive       ? "a positive finite number"
                               : s == sign::non_negative ? "a non-negative finite number"
                                                         : "a finite number";
        const std::string exp =
            std::string(expected) + (*unit ? std::string(" [") + unit + "]" : "");
        const auto* v = get(k, required, exp.c_str());
        if (!v) return std::nullopt;
        return number_value(*v, key(k), s, exp);
    }

    std::optional<double> number_value(const nlohmann::json& v, const std::string& name, sign s,
                                       const std::string& expected) const {
        if (!v.is_number()) {
            p_.add(name, "must be " + expected + ", got " + json_kind(v) + " " + brief(v));
            return std::nullopt;
        }
        const double x = v.get<double>();
        if (!std::isfinite(x) || (s == sign::positive && !(x > 0)) ||
            (s == sign::non_negative && !(x >= 0))) {
            // nlohmann prints a non-finite double as null; say what it is.
            const std::string shown = std::isnan(x)   ? std::string("NaN")
                                      : std::isinf(x) ? std::string(x > 0 ? "inf" : "-inf")
                                                      : brief(v);
            p_.add(name, "must be " + expected + ", got " + shown);
            return std::nullopt;
        }
        return x;
    }

    std::optional<long long> integer(std::string_view k, bool required, long long lo, long long hi,
                                     const char* expected) const {
        const auto* v = get(k, required, expected);
        if (!v) return std::nullopt;
        if (!v->is_number_integer()) {
            p_.add(key(k),
                   std::string("must be ") + expected + ", got " + json_kind(*v) + " " + brief(*v));
            return std::nullopt;
        }
        long long x = 0;
        if (v->is_number_unsigned()) {
            const auto u = v->get<std::uint64_t>();
            x = u > static_cast<std::uint64_t>(hi) ? hi + 1 : static_cast<long long>(u);
        } else {
            x = v->get<std::int64_t>();
        }
        if (x < lo || x > hi) {
            p_.add(key(k), std::string("must be ") + expected + ", got " + brief(*v));
            return std::nullopt;
        }
        return x;
    }

    std::optional<std::string> string(std::string_view k, bool required,
                                      const char* expected) const {
        const auto* v = get(k, required, expected);
        if (!v) return std::nullopt;
        if (!v->is_string()) {
            p_.add(key(k),
                   std::string("must be ") + expected + ", got " + json_kind(*v) + " " + brief(*v));
            return std::nullopt;
        }
        return v->get<std::string>();
    }

    problem_list& problems() const { return p_; }

  private:
    problem_list& p_;
    const nlohmann::json& obj_;
    std::string prefix_;
};

inline std::optional<std::vector<harmonic>> parse_harmonics(const fields& f, std::string_view k) {
    const auto* v = f.find(k);
    if (!v) return std::nullopt;
    const std::string name = f.key(k);
    const char* expected = "a non-empty array of [amplitude, phase_rad] pairs";
    if (!v->is_array() || v->empty()) {
        f.problems().add(name, std::string("must be ") + expected + ", got " + brief(*v));
        return std::nullopt;
    }
    std::vector<harmonic> out;
    bool ok = true;
    for (std::size_t n = 0; n < v->size(); ++n) {
        const auto& pair = (*v)[n];
        const std::string item = name + "[" + std::to_string(n) + "]";
        if (!pair.is_array() || pair.size() != 2) {
            f.problems().add(item, "must be an [amplitude, phase_rad] pair, got " + brief(pair));
            ok = false;
            continue;
        }
        const auto a = f.number_value(pair[0], item + "[0]", fields::sign::non_negative,
                                      "a non-negative finite amplitude");
        const auto ph =
            f.number_value(pair[1], item + "[1]", fields::sign::any, "a finite phase [rad]");
        if (a && ph)
            out.push_back({*a, *ph});
        else
            ok = false;
    }
    if (!ok) return std::nullopt;
    return out;
}

/// A "layout_parameters" object: each member a finite number or a string.
inline layout_parameters parse_layout_parameters(problem_list& problems, const nlohmann::json& o,
                                                 const std::string& key) {
    layout_parameters out;
    if (!o.is_object()) {
        problems.add(key,
                     std::string("must be an object of numbers and strings, got ") + json_kind(o));
        return out;
    }
    for (const auto& [k, v] : o.items()) {
        if (v.is_number()) {
            const double x = v.get<double>();
            if (std::isfinite(x))
                out.set(k, x);
            else
                problems.add(key + "." + k, "must be a finite number");
        } else if (v.is_string()) {
            out.set(k, v.get<std::string>());
        } else {
            problems.add(key + "." + k,
                         std::string("must be a number or a string, got ") + json_kind(v));
        }
    }
    return out;
}

inline nlohmann::json layout_parameters_to_json(const layout_parameters& p) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [k, v] : p.items()) {
        if (const auto* x = std::get_if<double>(&v))
            o[k] = *x;
        else
            o[k] = std::get<std::string>(v);
    }
    return o;
}

/// One subframe object of meta.json ("subframes[j]" is `base`), every
/// problem reported; missing members keep their defaults.
inline subframe parse_subframe(problem_list& problems, const nlohmann::json& so,
                               const std::string& base) {
    const fields fs(problems, so, base + ".");
    subframe s;
    if (auto x = fs.number("sensor_frequency_hz", true, fields::sign::positive, "Hz"))
        s.sensor_frequency_hz = *x;
    if (auto x = fs.number("phase_rad", true, fields::sign::any, "rad")) s.phase_rad = *x;
    if (auto x = fs.number("start_s", true, fields::sign::any, "s")) s.start_s = *x;
    if (auto x = fs.integer("plane", true, 0, 1 << 24, "a non-negative integer (raw plane index)"))
        s.plane = static_cast<int>(*x);
    if (auto px = fs.string("pixels", false, "\"all\", \"even\" or \"odd\"")) {
        if (*px == "all")
            s.pixels = pixel_set::all;
        else if (*px == "even")
            s.pixels = pixel_set::even;
        else if (*px == "odd")
            s.pixels = pixel_set::odd;
        else
            problems.add(base + ".pixels",
                         "must be \"all\", \"even\" or \"odd\", got " + json_quoted(*px));
    }
    if (auto x = fs.integer("sensor", false, 0, 1, "0 or 1")) s.sensor = static_cast<int>(*x);
    if (const auto* lp = fs.find("layout_parameters"))
        s.layout_params = parse_layout_parameters(problems, *lp, base + ".layout_parameters");
    return s;
}

/// A pixel set as meta.json names it: "all", "even", "odd".
inline const char* pixel_set_name(pixel_set p) {
    return p == pixel_set::even ? "even" : p == pixel_set::odd ? "odd" : "all";
}

/// A subframe as meta.json writes it: "pixels", "sensor" and
/// "layout_parameters" where they are not the default.
inline nlohmann::json subframe_to_json(const subframe& s) {
    nlohmann::json o = {{"sensor_frequency_hz", s.sensor_frequency_hz},
                        {"phase_rad", s.phase_rad},
                        {"start_s", s.start_s},
                        {"plane", s.plane}};
    if (s.pixels != pixel_set::all) o["pixels"] = pixel_set_name(s.pixels);
    if (s.sensor != 0) o["sensor"] = s.sensor;
    if (!s.layout_params.empty())
        o["layout_parameters"] = layout_parameters_to_json(s.layout_params);
    return o;
}

/// Harmonics as [[amplitude, phase_rad], ...].
inline nlohmann::json harmonics_to_json(const std::vector<harmonic>& hs) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& h : hs)
        a.push_back(nlohmann::json::array({h.amplitude, h.phase_rad}));
    return a;
}

/// A path inside the capture folder: relative, without "..", without NUL
/// (which the file system would take as the end of the name).
inline bool is_inside_folder(const std::string& name) {
    if (name.empty() || name.find('\0') != std::string::npos) return false;
    const std::filesystem::path p(name);
    if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
    for (const auto& part : p)
        if (part == "..") return false;
    return p.has_filename();
}

/// Why `name` cannot name a file of the capture folder, if it cannot.
inline std::optional<std::string> file_name_problem(const std::string& name) {
    if (name.find('\0') != std::string::npos)
        return "must not contain a NUL character (the file system would read the name up to "
               "it), got " +
               json_quoted(name);
    if (!is_inside_folder(name))
        return "must name a file inside the capture folder, got " + json_quoted(name);
    return std::nullopt;
}

/// Whether two names inside the capture folder name the same file ("raw.npy",
/// "./raw.npy" do, and so do "sub/raw.npy" and "sub//raw.npy").
inline bool same_file_name(const std::string& a, const std::string& b) {
    return std::filesystem::path(a).lexically_normal() ==
           std::filesystem::path(b).lexically_normal();
}

inline const std::set<std::string>& known_meta_keys() {
    static const std::set<std::string> keys{
        "format",           "version",      "width",
        "height",           "exposure_s",   "illumination",
        "sensor_harmonics", "layout",       "layout_parameters",
        "reference_time_s", "subframes",    "camera",
        "registration",     "raw",          "gain_e_per_dn",
        "offset_dn",        "intensity",    "full_well_e",
        "read_noise_e",     "adc_step_e",   "dark_current_e_per_s",
        "noise_free",       "saturation_dn"};
    return keys;
}

} // namespace detail

/// Reads capture_meta from a parsed meta.json document, reporting every
/// problem to `problems`. Unknown top-level keys go to `extra` if given.
inline capture_meta parse_capture_meta(const nlohmann::json& doc, problem_list& problems,
                                       nlohmann::json* extra = nullptr) {
    using detail::fields;
    capture_meta m;
    const std::size_t problems_before = problems.list().size();
    if (!doc.is_object()) {
        problems.add("", std::string("the document must be a JSON object, got ") +
                             detail::json_kind(doc));
        return m;
    }
    if (detail::nested_deeper_than(doc, detail::max_json_depth)) {
        problems.add("", "nests arrays and objects deeper than " +
                             std::to_string(detail::max_json_depth) +
                             " levels; this reader refuses it");
        return m;
    }
    const fields f(problems, doc, "");

    if (const auto fmt = f.string("format", true, "the string \"dtof-capture\""))
        if (*fmt != capture_format_name)
            problems.add("format", "must be \"dtof-capture\", got " + detail::json_quoted(*fmt));
    if (const auto* v = f.get("version", true, "the integer 1")) {
        if (!v->is_number_integer())
            problems.add("version", std::string("must be the integer 1, got ") +
                                        detail::json_kind(*v) + " " + detail::brief(*v));
        else if (*v != capture_format_version)
            problems.add("version", "is " + detail::brief(*v) +
                                        ": unsupported capture format version (this reader "
                                        "reads version 1)");
    }
    constexpr long long max_side = 1 << 20;
    if (const auto w = f.integer("width", true, 1, max_side, "a positive integer [pixels]"))
        m.width = static_cast<int>(*w);
    if (const auto h = f.integer("height", true, 1, max_side, "a positive integer [pixels]"))
        m.height = static_cast<int>(*h);
    if (const auto t = f.number("exposure_s", true, fields::sign::positive, "s")) m.exposure_s = *t;

    if (const auto* ill = f.get("illumination", true, "an object with \"frequency_hz\"")) {
        if (!ill->is_object()) {
            problems.add("illumination",
                         std::string("must be an object with \"frequency_hz\", got ") +
                             detail::json_kind(*ill));
        } else {
            const fields fi(problems, *ill, "illumination.");
            if (const auto fg = fi.number("frequency_hz", true, fields::sign::positive, "Hz"))
                m.illumination_hz = *fg;
            if (auto h = detail::parse_harmonics(fi, "harmonics")) m.illumination_harmonics = *h;
        }
    }
    if (auto h = detail::parse_harmonics(f, "sensor_harmonics")) m.sensor_harmonics = *h;

    if (const auto layout = f.string("layout", true, "a layout name such as \"sequential\"")) {
        if (layout->empty())
            problems.add("layout", "must be a non-empty layout name");
        else
            m.layout = *layout;
    }
    if (const auto* lp = f.find("layout_parameters"))
        m.layout_params = detail::parse_layout_parameters(problems, *lp, "layout_parameters");
    if (const auto t0 = f.number("reference_time_s", true, fields::sign::any, "s"))
        m.reference_time_s = *t0;

    if (const auto* subs = f.get("subframes", true, "a non-empty array of subframe objects")) {
        if (!subs->is_array() || subs->empty()) {
            problems.add("subframes", "must be a non-empty array of subframe objects, got " +
                                          detail::brief(*subs));
        } else {
            for (std::size_t j = 0; j < subs->size(); ++j) {
                const auto& so = (*subs)[j];
                const std::string base = "subframes[" + std::to_string(j) + "]";
                if (!so.is_object()) {
                    problems.add(base,
                                 std::string("must be an object, got ") + detail::json_kind(so));
                    continue;
                }
                m.subframes.push_back(detail::parse_subframe(problems, so, base));
            }
        }
    }

    if (const auto* cam = f.find("camera")) {
        if (!cam->is_object()) {
            problems.add("camera", std::string("must be an object {focal_px, cx, cy}, got ") +
                                       detail::json_kind(*cam));
        } else {
            const fields fc(problems, *cam, "camera.");
            const auto fp = fc.number("focal_px", true, fields::sign::positive, "pixels");
            const auto cx = fc.number("cx", true, fields::sign::any, "pixels");
            const auto cy = fc.number("cy", true, fields::sign::any, "pixels");
            if (fp && cx && cy) m.camera = pinhole{*fp, *cx, *cy};
        }
    }

    if (const auto* reg = f.find("registration")) {
        const char* expected = "a 2x3 array [[m0, m1, m2], [m3, m4, m5]] of finite numbers";
        const bool shape_ok = reg->is_array() && reg->size() == 2 && (*reg)[0].is_array() &&
                              (*reg)[0].size() == 3 && (*reg)[1].is_array() &&
                              (*reg)[1].size() == 3;
        if (!shape_ok) {
            problems.add("registration",
                         std::string("must be ") + expected + ", got " + detail::brief(*reg));
        } else {
            affine2 a;
            bool ok = true;
            for (int r = 0; r < 2; ++r)
                for (int c = 0; c < 3; ++c) {
                    const auto x = f.number_value((*reg)[r][c],
                                                  "registration[" + std::to_string(r) + "][" +
                                                      std::to_string(c) + "]",
                                                  fields::sign::any, "a finite number");
                    if (x)
                        a.m[static_cast<std::size_t>(3 * r + c)] = *x;
                    else
                        ok = false;
                }
            if (ok) m.registration = a;
        }
    }

    if (const auto raw = f.string("raw", true, "the raw file name, e.g. \"raw.npy\"")) {
        if (auto bad = detail::file_name_problem(*raw))
            problems.add("raw", *bad);
        else
            m.raw = *raw;
    }
    if (const auto g = f.number("gain_e_per_dn", false, fields::sign::positive, "electrons per DN"))
        m.gain_e_per_dn = *g;
    if (const auto o = f.number("offset_dn", false, fields::sign::any, "DN")) m.offset_dn = *o;
    if (const auto c = f.integer("saturation_dn", false, 1, 65535,
                                 "an integer code from 1 to 65535 (a uint16 sample at or above it "
                                 "is saturated)"))
        m.saturation_dn = static_cast<int>(*c);
    if (m.gain_e_per_dn && m.offset_dn) {
        // electrons = gain * (dn - offset) for every uint16 dn must fit a float32.
        const double gain = *m.gain_e_per_dn, offset = *m.offset_dn;
        const double worst = gain * std::max(std::fabs(offset), std::fabs(65535.0 - offset));
        if (!(worst <= static_cast<double>(std::numeric_limits<float>::max()))) {
            // Blame the offset unless the gain alone overflows.
            const double flt_max = std::numeric_limits<float>::max();
            const bool blame_offset = gain * 65535.0 <= flt_max;
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "is %.6g: with \"%s\" %.6g, electrons = gain_e_per_dn * (dn - "
                          "offset_dn) reach %.3g for a uint16 dn, beyond the float32 range (%.3g)",
                          blame_offset ? offset : gain,
                          blame_offset ? "gain_e_per_dn" : "offset_dn",
                          blame_offset ? gain : offset, worst, flt_max);
            problems.add(blame_offset ? "offset_dn" : "gain_e_per_dn", buf);
        }
    }
    if (const auto in = f.string("intensity", false, "a file name, e.g. \"intensity.npy\"")) {
        if (auto bad = detail::file_name_problem(*in))
            problems.add("intensity", *bad);
        else if (!m.raw.empty() && detail::same_file_name(*in, m.raw))
            problems.add("intensity", "names the same file as \"raw\" (" +
                                          detail::json_quoted(*in) +
                                          "): the intensity planes need a file of their own");
        else
            m.intensity = *in;
    }
    if (const auto fw = f.number("full_well_e", false, fields::sign::positive, "electrons"))
        m.full_well_e = *fw;
    if (const auto r = f.number("read_noise_e", false, fields::sign::non_negative,
                                "electrons per bucket, standard deviation"))
        m.read_noise_e = *r;
    if (const auto q =
            f.number("adc_step_e", false, fields::sign::positive, "electrons per ADC code"))
        m.adc_step_e = *q;
    if (const auto d = f.number("dark_current_e_per_s", false, fields::sign::non_negative,
                                "electrons per second per bucket"))
        m.dark_current_e_per_s = *d;
    if (const auto* nf = f.find("noise_free")) {
        if (!nf->is_boolean())
            problems.add("noise_free", std::string("must be true or false, got ") +
                                           detail::json_kind(*nf) + " " + detail::brief(*nf));
        else
            m.noise_free = nf->get<bool>();
    }

    // What the layout allows: its own validate(), from the registry by name
    // (no reader knows a layout by its name). Only on an otherwise sound
    // document: a layout's checks read the fields parsed above.
    if (problems.list().size() == problems_before) {
        try {
            const any_layout layout = layout_registry::global().make(m.layout);
            layout.validate(m, m.plane_count());
        } catch (const layout_error& e) {
            // the layout's first objection, without its own "layout "X": " prefix
            std::string why = e.what();
            const std::string own = "layout \"" + m.layout + "\": ";
            if (why.rfind(own, 0) == 0) why.erase(0, own.size());
            problems.add("layout", detail::json_quoted(m.layout) + " rejects the capture: " + why);
        }
    }

    if (extra) {
        *extra = nlohmann::json::object();
        for (const auto& [k, v] : doc.items())
            if (!detail::known_meta_keys().count(k)) (*extra)[k] = v;
    }
    return m;
}

/// Parses meta.json text: nesting deeper than max_json_depth, NaN / Infinity
/// literals and overflowing numbers are reported with their key, other syntax
/// errors with their position.
inline std::optional<nlohmann::json> parse_meta_text(const std::string& text,
                                                     problem_list& problems) {
    if (const auto deep = detail::find_deep_nesting(text, detail::max_json_depth)) {
        problems.add(deep->key, "nests arrays and objects deeper than " +
                                    std::to_string(detail::max_json_depth) + " levels (line " +
                                    std::to_string(deep->line) + "); this reader refuses it");
        return std::nullopt;
    }
    if (const auto bad = detail::find_nonfinite_literal(text)) {
        problems.add(bad->key, "is " + bad->token + " (line " + std::to_string(bad->line) +
                                   "): every number must be finite, and strict JSON has no "
                                   "NaN or Infinity (Python: json.dump(..., allow_nan=False))");
        return std::nullopt;
    }
    try {
        return nlohmann::json::parse(text, nullptr, true, false);
    } catch (const nlohmann::json::exception& e) {
        problems.add("", std::string("not valid JSON: ") + e.what());
        return std::nullopt;
    }
}

/// The meta.json document of `m`; keys of `extra` that the format does not
/// define are kept.
inline nlohmann::json capture_meta_to_json(const capture_meta& m,
                                           const nlohmann::json& extra = nlohmann::json::object()) {
    using nlohmann::json;
    json doc = json::object();
    doc["format"] = capture_format_name;
    doc["version"] = capture_format_version;
    doc["width"] = m.width;
    doc["height"] = m.height;
    doc["exposure_s"] = m.exposure_s;
    doc["illumination"] = {{"frequency_hz", m.illumination_hz},
                           {"harmonics", detail::harmonics_to_json(m.illumination_harmonics)}};
    doc["sensor_harmonics"] = detail::harmonics_to_json(m.sensor_harmonics);
    doc["layout"] = m.layout;
    if (!m.layout_params.empty())
        doc["layout_parameters"] = detail::layout_parameters_to_json(m.layout_params);
    doc["reference_time_s"] = m.reference_time_s;
    json subs = json::array();
    for (const auto& s : m.subframes)
        subs.push_back(detail::subframe_to_json(s));
    doc["subframes"] = std::move(subs);
    if (m.camera)
        doc["camera"] = {
            {"focal_px", m.camera->focal_px}, {"cx", m.camera->cx}, {"cy", m.camera->cy}};
    if (m.registration) {
        const auto& a = m.registration->m;
        doc["registration"] =
            json::array({json::array({a[0], a[1], a[2]}), json::array({a[3], a[4], a[5]})});
    }
    doc["raw"] = m.raw;
    if (m.gain_e_per_dn) doc["gain_e_per_dn"] = *m.gain_e_per_dn;
    if (m.offset_dn) doc["offset_dn"] = *m.offset_dn;
    if (m.saturation_dn) doc["saturation_dn"] = *m.saturation_dn;
    if (m.intensity) doc["intensity"] = *m.intensity;
    if (m.full_well_e) doc["full_well_e"] = *m.full_well_e;
    if (m.read_noise_e) doc["read_noise_e"] = *m.read_noise_e;
    if (m.adc_step_e) doc["adc_step_e"] = *m.adc_step_e;
    if (m.dark_current_e_per_s) doc["dark_current_e_per_s"] = *m.dark_current_e_per_s;
    if (m.noise_free) doc["noise_free"] = true;
    if (extra.is_object())
        for (const auto& [k, v] : extra.items())
            if (!detail::known_meta_keys().count(k)) doc[k] = v;
    return doc;
}

} // namespace dtof::io
