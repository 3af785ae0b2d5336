// The one argument parser (proto/cli/flags.h) in-process, and as users meet it in the three
// programs: `--x v` and `--x=v`, one line and exit status 2 for every unknown or malformed flag.
#include "cli/flags.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "errors/errors.h"

namespace {

using stipple::InvalidInput;
namespace flags = stipple::flags;

struct Parsed {
  int port = 8080;
  std::string host = "127.0.0.1";
  bool quiet = false;
};

// A small table like the programs' own.
bool parse(const std::vector<std::string>& args, Parsed& p) {
  CLI::App app{"test", "test"};
  flags::configure(app);
  flags::add_int(app, "--port", p.port, 0, 65535, "port");
  app.add_option("--host", p.host, "host");
  app.add_flag("--quiet", p.quiet, "quiet");
  return flags::parse(app, args);
}

std::string error_of(const std::vector<std::string>& args) {
  Parsed p;
  try {
    parse(args, p);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

TEST(Flags, DefaultsStayWhenAFlagIsNotGiven) {
  Parsed p;
  ASSERT_TRUE(parse({}, p));
  EXPECT_EQ(p.port, 8080);
  EXPECT_EQ(p.host, "127.0.0.1");
  EXPECT_FALSE(p.quiet);
}

TEST(Flags, AcceptsSpaceAndEqualsForms) {
  Parsed p;
  ASSERT_TRUE(parse({"--port", "9000", "--host=0.0.0.0", "--quiet"}, p));
  EXPECT_EQ(p.port, 9000);
  EXPECT_EQ(p.host, "0.0.0.0");
  EXPECT_TRUE(p.quiet);
  ASSERT_TRUE(parse({"--port=0"}, p));
  EXPECT_EQ(p.port, 0);
}

TEST(Flags, TheLastOfARepeatedFlagWins) {
  Parsed p;
  ASSERT_TRUE(parse({"--port", "1", "--port", "2"}, p));
  EXPECT_EQ(p.port, 2);
}

TEST(Flags, UnknownFlagIsOneLineNamingIt) {
  const std::string e = error_of({"--port", "1", "--frobnicate", "3"});
  EXPECT_NE(e.find("unknown option --frobnicate"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_NE(error_of({"--frob=3"}).find("unknown option --frob"), std::string::npos);
}

TEST(Flags, MalformedOrOutOfRangeIntegersNameTheFlagAndTheValue) {
  for (const char* bad : {"x", "12x", "", "70000", "-1", "1.5", " 1"}) {
    const std::string e = error_of({"--port", bad});
    EXPECT_NE(e.find("--port must be an integer in [0, 65535], got '" + std::string(bad) + "'"),
              std::string::npos)
        << bad << ": " << e;
  }
}

TEST(Flags, MissingValueAndStrayArgumentAreRefused) {
  EXPECT_EQ(error_of({"--port"}), "--port needs a value");
  EXPECT_NE(error_of({"stray"}).find("unexpected argument 'stray'"), std::string::npos);
}

TEST(Flags, HelpReturnsFalse) {
  Parsed p;
  testing::internal::CaptureStdout();
  EXPECT_FALSE(parse({"--help"}, p));
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_NE(help.find("--port INT=8080"), std::string::npos) << help;
}

TEST(Flags, NumberParsersAreWholeAndBounded) {
  EXPECT_EQ(flags::parse_int("--n", "-5", -10, 10), -5);
  EXPECT_THROW(flags::parse_int("--n", "11", -10, 10), InvalidInput);
  EXPECT_EQ(flags::parse_uint("--seed", "18446744073709551615"), UINT64_MAX);
  EXPECT_THROW(flags::parse_uint("--seed", "-1"), InvalidInput);
  EXPECT_DOUBLE_EQ(flags::parse_double("--gamma", "2.5", 0, 10), 2.5);
  EXPECT_THROW(flags::parse_double("--gamma", "nan", 0, 10), InvalidInput);
  EXPECT_THROW(flags::parse_double("--gamma", "2.5x", 0, 10), InvalidInput);
  EXPECT_EQ(flags::parse_size("--max-upload", "512M"), 512ull << 20);
  EXPECT_EQ(flags::parse_size("--max-upload", "2g"), 2ull << 30);
  EXPECT_EQ(flags::parse_size("--max-upload", "100000"), 100000u);
  EXPECT_THROW(flags::parse_size("--max-upload", "0"), InvalidInput);
  EXPECT_THROW(flags::parse_size("--max-upload", "M"), InvalidInput);
}

struct RunResult {
  int status;
  std::string out;  // stdout and stderr
};

RunResult run(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  RunResult r{-1, {}};
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

size_t lines(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

// Each program: a bad flag exits 2 with one line that names it, --help exits 0.
void expect_refused(const std::string& program, const std::string& args, const std::string& names) {
  const RunResult r = run(program + " " + args);
  EXPECT_EQ(r.status, 2) << args << ": " << r.out;
  EXPECT_EQ(lines(r.out), 1u) << args << ": " << r.out;
  EXPECT_NE(r.out.find(names), std::string::npos) << args << ": " << r.out;
}

TEST(FlagsInPrograms, ServerRefusesUnknownAndMalformedFlags) {
  const std::string s = STIPPLE_SERVER_BIN;
  expect_refused(s, "--frobnicate 3", "unknown option --frobnicate");
  expect_refused(s, "--port 70000", "--port must be an integer");
  expect_refused(s, "--port=abc", "got 'abc'");
  expect_refused(s, "--max-upload 12Q", "--max-upload");
  expect_refused(s, "--port", "--port needs a value");
  EXPECT_EQ(run(s + " --help").status, 0);
}

TEST(FlagsInPrograms, WorkerRefusesUnknownAndMalformedFlags) {
  const std::string w = STIPPLE_WORKER_BIN;
  expect_refused(w, "", "--data");
  expect_refused(w, "--data /nonexistent --bogus", "unknown option --bogus");
  expect_refused(w, "--data /nonexistent --poll-ms 1",
                 "--poll-ms must be an integer in [10, 60000]");
  expect_refused(w, "--data /nonexistent --threads=-3", "--threads");
  EXPECT_EQ(run(w + " --help").status, 0);
}

TEST(FlagsInPrograms, CliCommandsRefuseUnknownAndMalformedOptions) {
  const std::string c = STIPPLE_CLI_BIN;
  expect_refused(c, "build m.obj -o out --frobnicate 3", "unknown option --frobnicate");
  expect_refused(c, "build m.obj -o out --seed=-1", "--seed");
  expect_refused(c, "render dir -o /tmp/v.png --elevation 100", "--elevation must be a number");
  expect_refused(c, "render dir -o /tmp/v.png --width", "--width needs a value");
  expect_refused(c, "info --bogus x.drc", "unknown option --bogus");
  for (const char* help : {"build --help", "render --help", "info -h", "export --help"}) {
    EXPECT_EQ(run(c + " " + help).status, 0) << help;
  }
}

}  // namespace
