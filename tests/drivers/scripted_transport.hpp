#pragma once
// A transport that records what the host sends and answers from a script,
// so the USBTMC session is checked against exact byte sequences.
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include <dtof/drivers/errors.hpp>
#include <dtof/drivers/transport.hpp>

namespace dtof::drivers::test {

struct scripted_transport : transport {
    using bytes = std::vector<std::uint8_t>;
    struct control_call {
        control_setup setup;
        std::size_t length;
    };
    std::vector<bytes> sent;
    std::deque<std::function<bytes(std::size_t)>> bulk_in_script;
    std::deque<bytes> control_script;
    std::vector<control_call> controls;
    int halts_out = 0, halts_in = 0;
    /// The n-th bulk OUT transfer (1-based) times out; 0: none does.
    int bulk_out_timeout_at = 0;
    std::size_t packet = 64;

    void bulk_out(std::span<const std::uint8_t> b, milliseconds t) override {
        sent.emplace_back(b.begin(), b.end());
        if (static_cast<int>(sent.size()) == bulk_out_timeout_at)
            throw timeout_error("scripted: bulk OUT not accepted within " +
                                std::to_string(t.count()) + " ms");
    }
    bytes bulk_in(std::size_t max, milliseconds t) override {
        if (bulk_in_script.empty())
            throw timeout_error("scripted: nothing to read within " + std::to_string(t.count()) +
                                " ms");
        auto f = bulk_in_script.front();
        bulk_in_script.pop_front();
        auto r = f(max);
        if (r.size() > max) throw usb_error(-8, "scripted: overflow");
        return r;
    }
    std::size_t control_in(const control_setup& s, std::span<std::uint8_t> d,
                           milliseconds) override {
        controls.push_back({s, d.size()});
        if (control_script.empty())
            throw endpoint_stalled(-9, "scripted: unexpected control request");
        auto r = control_script.front();
        control_script.pop_front();
        std::size_t n = 0;
        for (; n < r.size() && n < d.size(); ++n)
            d[n] = r[n];
        return n;
    }
    void clear_halt(bool in) override { ++(in ? halts_in : halts_out); }
    std::uint8_t bulk_in_endpoint() const override { return 0x81; }
    std::uint8_t bulk_out_endpoint() const override { return 0x02; }
    std::uint8_t interface_number() const override { return 3; }
    std::size_t max_packet_size() const override { return packet; }
    std::string describe() const override { return "scripted transport"; }

    /// Queue one DEV_DEP_MSG_IN answer built from the tag of the last request sent.
    void answer(std::string payload, bool eom = true) {
        bulk_in_script.push_back([this, payload, eom](std::size_t) {
            const auto& req = sent.back();
            const std::uint8_t tag = req[1];
            bytes f(12, 0);
            f[0] = 2;
            f[1] = tag;
            f[2] = static_cast<std::uint8_t>(~tag);
            f[4] = static_cast<std::uint8_t>(payload.size());
            f[5] = static_cast<std::uint8_t>(payload.size() >> 8);
            f[8] = eom ? 1 : 0;
            for (char c : payload)
                f.push_back(static_cast<std::uint8_t>(c));
            while (f.size() % 4)
                f.push_back(0);
            return f;
        });
    }
    void raw(bytes b) {
        bulk_in_script.push_back([b](std::size_t) { return b; });
    }
};

} // namespace dtof::drivers::test
