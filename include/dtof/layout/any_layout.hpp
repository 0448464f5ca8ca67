#pragma once
// A sensor layout chosen at run time (from meta.json's "layout"), with the
// same operations as the concept. Copies share the (immutable) layout.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "arrangement.hpp"
#include "checks.hpp"
#include "concept.hpp"

namespace dtof {

class any_layout {
  public:
    template <class L>
    requires(sensor_layout<std::remove_cvref_t<L>> &&
             !std::is_same_v<std::remove_cvref_t<L>, any_layout>)
        any_layout(L&& layout) // NOLINT: implicit on purpose, any layout converts
        : self_(std::make_shared<model<std::remove_cvref_t<L>>>(std::forward<L>(layout))) {}

    std::string_view name() const { return self_->name(); }
    int subframe_at(const capture_meta& m, int plane, int x, int y) const {
        return self_->subframe_at(m, plane, x, y);
    }
    std::array<double, 2> scene_position(const capture_meta& m, int subframe, int x, int y) const {
        return self_->scene_position(m, subframe, x, y);
    }
    void validate(const capture_meta& m, int plane_count) const { self_->validate(m, plane_count); }
    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid) const {
        self_->demultiplex(m, raw, subframe, out, valid);
    }
    /// The same, and the noise variance of each output value relative to one
    /// raw sample's: what the layout reports if it can (an optional 6-argument
    /// demultiplex, see concept.hpp), else 1 wherever the value is valid.
    void demultiplex(const capture_meta& m, const raw_planes& raw, int subframe,
                     image_view<float> out, image_view<std::uint8_t> valid,
                     image_view<float> noise_scale) const {
        self_->demultiplex_scaled(m, raw, subframe, out, valid, noise_scale);
    }
    /// Whether the layout arranges a plan's subframes itself (has arrange()).
    bool arranges() const { return self_->arranges(); }
    /// Where each of `subframe_count` subframes goes, checked for consistency
    /// (check_placements); layout_error if the layout cannot hold that many
    /// or does not arrange subframes at all.
    arrangement arrange(int subframe_count) const {
        if (!arranges())
            throw layout_error("layout \"" + std::string(name()) +
                               "\" does not arrange subframes itself (it has no arrange(int) "
                               "member, docs/layouts.md): build its capture_meta by hand");
        if (subframe_count < 1)
            throw layout_error("layout \"" + std::string(name()) + "\": cannot arrange " +
                               std::to_string(subframe_count) + " subframes");
        arrangement a = self_->arrange(subframe_count);
        check_placements(name(), a, subframe_count);
        return a;
    }
    /// The placement (slot, input, ...) the layout gives subframe j of a
    /// capture it arranged: j's plane, pixels, sensor and parameters must be
    /// those of the layout's arrangement of as many subframes.
    placement placement_of(const capture_meta& m, int subframe) const {
        layout_checks::subframe_index(name(), m, subframe);
        const arrangement a = arrange(static_cast<int>(m.subframes.size()));
        const auto& s = m.subframes[static_cast<std::size_t>(subframe)];
        for (const auto& p : a.subframes)
            if (placed_at(s, p)) return p;
        throw layout_error("layout \"" + std::string(name()) + "\": subframe " +
                           std::to_string(subframe) + " (plane " + std::to_string(s.plane) +
                           ", pixels \"" + layout_checks::pixels_name(s.pixels) + "\", sensor " +
                           std::to_string(s.sensor) + ") is not where the layout arranges any of " +
                           std::to_string(m.subframes.size()) + " subframes");
    }
    /// Demultiplexes flags (1 = flagged) as flags: out(x, y) = 1 where any raw
    /// sample that the subframe's value at (x, y) comes from is flagged.
    void demultiplex_mask(const capture_meta& m, const plane_stack<std::uint8_t>& masks,
                          int subframe, image_view<std::uint8_t> out) const {
        self_->demultiplex_mask(m, masks, subframe, out);
    }
    /// The raw plane that is the subframe's image as it stands, or -1.
    int identity_plane(const capture_meta& m, int subframe) const {
        return self_->identity_plane(m, subframe);
    }
    /// The concrete layout, or nullptr if it is not an L.
    template <class L>
    const L* target() const {
        auto p = dynamic_cast<const model<L>*>(self_.get());
        return p ? &p->layout : nullptr;
    }

  private:
    struct interface {
        virtual ~interface() = default;
        virtual std::string_view name() const = 0;
        virtual int subframe_at(const capture_meta&, int, int, int) const = 0;
        virtual std::array<double, 2> scene_position(const capture_meta&, int, int, int) const = 0;
        virtual void validate(const capture_meta&, int) const = 0;
        virtual void demultiplex(const capture_meta&, const raw_planes&, int, image_view<float>,
                                 image_view<std::uint8_t>) const = 0;
        virtual void demultiplex_scaled(const capture_meta&, const raw_planes&, int,
                                        image_view<float>, image_view<std::uint8_t>,
                                        image_view<float>) const = 0;
        virtual bool arranges() const = 0;
        virtual arrangement arrange(int) const = 0;
        virtual void demultiplex_mask(const capture_meta&, const plane_stack<std::uint8_t>&, int,
                                      image_view<std::uint8_t>) const = 0;
        virtual int identity_plane(const capture_meta&, int) const = 0;
    };
    template <class L>
    struct model final : interface {
        L layout;
        explicit model(L l) : layout(std::move(l)) {}
        std::string_view name() const override { return L::name; }
        int subframe_at(const capture_meta& m, int p, int x, int y) const override {
            return layout.subframe_at(m, p, x, y);
        }
        std::array<double, 2> scene_position(const capture_meta& m, int s, int x,
                                             int y) const override {
            return layout.scene_position(m, s, x, y);
        }
        void validate(const capture_meta& m, int n) const override { layout.validate(m, n); }
        void demultiplex(const capture_meta& m, const raw_planes& raw, int s, image_view<float> out,
                         image_view<std::uint8_t> valid) const override {
            layout.demultiplex(m, raw, s, out, valid);
        }
        void demultiplex_scaled(const capture_meta& m, const raw_planes& raw, int s,
                                image_view<float> out, image_view<std::uint8_t> valid,
                                image_view<float> scale) const override {
            if constexpr (requires { layout.demultiplex(m, raw, s, out, valid, scale); }) {
                layout.demultiplex(m, raw, s, out, valid, scale);
            } else {
                layout.demultiplex(m, raw, s, out, valid);
                if (!scale.data) return;
                for (int y = 0; y < out.height; ++y)
                    for (int x = 0; x < out.width; ++x)
                        scale(x, y) = valid(x, y) ? 1.0f : std::numeric_limits<float>::quiet_NaN();
            }
        }
        bool arranges() const override {
            return requires {
                layout.arrange(1);
            };
        }
        arrangement arrange(int n) const override {
            if constexpr (requires {
                              { layout.arrange(n) } -> std::convertible_to<arrangement>;
                          })
                return layout.arrange(n);
            else
                return {};
        }
        void demultiplex_mask(const capture_meta& m, const plane_stack<std::uint8_t>& masks, int s,
                              image_view<std::uint8_t> out) const override {
            if constexpr (requires { layout.demultiplex_mask(m, masks, s, out); }) {
                layout.demultiplex_mask(m, masks, s, out);
            } else {
                // the layout's own arithmetic on 0/1: a value made of any flagged
                // sample with a non-zero weight is non-zero
                std::vector<float> numbers(masks.pixels.size());
                for (std::size_t i = 0; i < numbers.size(); ++i)
                    numbers[i] = masks.pixels[i] ? 1.0f : 0.0f;
                const raw_planes as_numbers(masks.planes, masks.height, masks.width,
                                            std::move(numbers));
                image_buffer<float> value(m.width, m.height, 0.0f);
                image_buffer<std::uint8_t> valid(m.width, m.height, 0);
                layout.demultiplex(m, as_numbers, s, value.view(), valid.view());
                require_size(out, m.width, m.height, "demultiplex_mask output");
                for (int y = 0; y < m.height; ++y)
                    for (int x = 0; x < m.width; ++x)
                        out(x, y) = valid(x, y) && value(x, y) != 0.0f ? 1 : 0;
            }
        }
        int identity_plane(const capture_meta& m, int s) const override {
            if constexpr (requires {
                              { layout.identity_plane(m, s) } -> std::convertible_to<int>;
                          })
                return layout.identity_plane(m, s);
            else
                return -1;
        }
    };
    std::shared_ptr<const interface> self_;
};

} // namespace dtof
