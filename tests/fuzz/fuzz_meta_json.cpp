// The meta.json parser and validator on the text alone: parse, check every
// rule (collecting problems), and for a document that passes, the round trip
// through capture_meta_to_json must pass again and describe() must work.
#include <dtof/io/capture.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace dtof::io;
    const std::string text(dtof_fuzz::as_text(data, size));
    problem_list p("meta.json", true);
    const auto doc = parse_meta_text(text, p);
    if (!doc) {
        if (p.empty()) std::abort(); // a refusal always says why
        return 0;
    }
    nlohmann::json extra;
    const auto m = parse_capture_meta(*doc, p, &extra);
    if (!p.empty()) return 0;
    (void)describe(m);
    // What the reader accepts, the writer writes and the reader accepts again.
    const nlohmann::json again = capture_meta_to_json(m, extra);
    problem_list q("meta.json (rewritten)", true);
    const auto reread = parse_meta_text(again.dump(2), q);
    if (!reread) std::abort();
    (void)parse_capture_meta(*reread, q);
    if (!q.empty()) std::abort();
    return 0;
}
