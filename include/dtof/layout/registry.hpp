#pragma once
// Layouts by name: meta.json's "layout" string picks the policy here, so no
// code elsewhere switches on names. The built-in three are registered; a user
// layout registers once (layout_registry::global().add<my_layout>()) and every
// tool that reads captures through the registry understands it.
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "any_layout.hpp"
#include "arrangement.hpp"
#include "checkerboard.hpp"
#include "dual_sensor.hpp"
#include "sequential.hpp"

namespace dtof {

class layout_registry {
  public:
    using factory = std::function<any_layout()>;

    /// An empty registry; global() is the one pre-filled with the built-ins.
    layout_registry() = default;

    /// Registers a factory under `name`; throws layout_error if the name is taken
    /// and `replace` is false.
    void add(std::string name, factory make, bool replace = false) {
        if (name.empty()) throw layout_error("layout registry: a layout needs a non-empty name");
        if (!make) throw layout_error("layout registry: empty factory for layout \"" + name + "\"");
        probe(name, make());
        std::lock_guard lock(mutex_);
        if (!replace && factories_.count(name))
            throw layout_error("layout registry: a layout named \"" + name +
                               "\" is already registered (pass replace = true to override it)");
        factories_[std::move(name)] = std::move(make);
    }
    /// Registers a layout value under its own L::name.
    template <sensor_layout L>
    void add(L prototype = L{}, bool replace = false) {
        add(
            std::string(L::name), [p = std::move(prototype)] { return any_layout(p); }, replace);
    }

    bool contains(std::string_view name) const {
        std::lock_guard lock(mutex_);
        return factories_.count(std::string(name)) != 0;
    }
    std::vector<std::string> names() const {
        std::lock_guard lock(mutex_);
        std::vector<std::string> out;
        for (const auto& kv : factories_)
            out.push_back(kv.first);
        return out;
    }
    /// The layout registered as `name`, or layout_error listing the known names.
    any_layout make(std::string_view name) const {
        factory f;
        {
            std::lock_guard lock(mutex_);
            auto it = factories_.find(std::string(name));
            if (it != factories_.end()) f = it->second;
        }
        if (!f) {
            std::string known;
            for (const auto& n : names())
                known += (known.empty() ? "\"" : ", \"") + n + "\"";
            throw layout_error("unknown sensor layout \"" + std::string(name) +
                               "\" (key \"layout\"); known: " + known);
        }
        return f();
    }

    /// The process-wide registry, holding sequential, checkerboard and dual_sensor.
    static layout_registry& global() {
        static layout_registry r = with_builtins();
        return r;
    }

    /// Largest subframe count the registration probe arranges.
    static constexpr int probed_subframes = 8;

  private:
    /// A layout that arranges subframes is proved at registration: every
    /// count it accepts (1..probed_subframes) must give a consistent
    /// arrangement that its own validate() and subframe_at() agree with, on a
    /// small frame. A contradiction is refused here, naming the layout.
    static void probe(const std::string& name, const any_layout& layout) {
        if (layout.name() != name)
            throw layout_error("layout registry: the factory for \"" + name +
                               "\" makes a layout named \"" + std::string(layout.name()) + "\"");
        if (!layout.arranges()) return;
        int accepted = 0;
        for (int n = 1; n <= probed_subframes; ++n) {
            arrangement a;
            try {
                a = layout.arrange(n);
            } catch (const arrangement_error& e) {
                throw arrangement_error("layout registry: refused \"" + name + "\": " + e.what());
            } catch (const layout_error&) {
                continue; // a count the layout does not hold
            }
            capture_meta m;
            m.width = m.height = 8;
            m.exposure_s = 1e-3;
            m.illumination_hz = 1e7;
            m.layout = name;
            m.subframes.resize(static_cast<std::size_t>(n));
            for (int j = 0; j < n; ++j)
                m.subframes[static_cast<std::size_t>(j)].sensor_frequency_hz = 1e7;
            apply_placements(a, m);
            if (a.sensors() > 1) m.registration = affine2{};
            try {
                check_arrangement(layout, m);
            } catch (const layout_error& e) {
                throw arrangement_error("layout registry: refused \"" + name + "\": arranging " +
                                        std::to_string(n) + " subframes: " + e.what());
            }
            ++accepted;
        }
        if (accepted == 0)
            throw layout_error("layout registry: refused \"" + name +
                               "\": its arrange() accepts no subframe count from 1 to " +
                               std::to_string(probed_subframes));
    }

    static layout_registry with_builtins() {
        layout_registry r;
        r.add<sequential>();
        r.add<checkerboard>();
        r.add<dual_sensor>();
        return r;
    }
    layout_registry(layout_registry&& o) noexcept : factories_(std::move(o.factories_)) {}

    mutable std::mutex mutex_;
    std::map<std::string, factory, std::less<>> factories_;
};

/// The layout a capture names in meta.layout, from the global registry.
inline any_layout layout_of(const capture_meta& meta) {
    return layout_registry::global().make(meta.layout);
}

} // namespace dtof
