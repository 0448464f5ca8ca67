#pragma once
// Runs the dtof tool as a user would (a shell command line), capturing its
// exit status, stdout and stderr. Each test program has its own work folder
// (DTOF_TEST_WORK), emptied once at its first use.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace cli_test {

namespace fs = std::filesystem;

struct run_result {
    int status = -1;
    std::string out, err;
};

inline std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

inline fs::path work_dir() {
    static const fs::path dir = [] {
        fs::path d = DTOF_TEST_WORK;
        fs::remove_all(d);
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

/// Lines in s (its newlines).
inline int lines(const std::string& s) {
    int n = 0;
    for (char c : s)
        n += c == '\n';
    return n;
}

/// s in single quotes for the shell.
inline std::string quoted(const std::string& s) {
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

/// Runs `program` with `args` (a shell command line).
inline run_result run_program(const std::string& program, const std::string& args) {
    const fs::path out = work_dir() / "stdout.txt", err = work_dir() / "stderr.txt";
    const std::string cmd =
        quoted(program) + " " + args + " >" + quoted(out.string()) + " 2>" + quoted(err.string());
    const int raw = std::system(cmd.c_str());
    run_result r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

/// Runs the tool under test (DTOF_TOOL).
inline run_result run_tool(const std::string& args) {
    return run_program(DTOF_TOOL, args);
}

} // namespace cli_test
