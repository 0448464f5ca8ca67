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
    };
    std::shared_ptr<const interface> self_;
};

} // namespace dtof
