#pragma once
// The checks run on a mesh file's bytes before OpenMesh parses it (internal to worker/mesh).
// OpenMesh's readers trust what a file declares: a face "of 2,000,000,000 corners" makes them
// push two billion indices, a NaN breaks the STL reader's ordered map, an unparsable OBJ vertex
// is skipped and renumbers every later one. Each prescan walks the bytes once, refuses such a file
// with a one-line InvalidInput, and says what OpenMesh should report back.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace stipple::mesh_input {

// What the prescan learnt, to compare with what OpenMesh passed on (never used to allocate).
struct Expected {
  int64_t vertices = -1;  // -1: the format does not say (STL)
  int64_t faces = -1;     // face records OpenMesh should hand to the importer
  int64_t skipped = 0;    // faces the reader itself drops (OBJ: fewer than 3 distinct corners)
};

Expected prescan_obj(const std::filesystem::path& path, std::string_view data);
Expected prescan_off(const std::filesystem::path& path, std::string_view data);
// `binary` is set to the STL flavour found (binary when the size is exactly 84 + 50 n).
Expected prescan_stl(const std::filesystem::path& path, std::string_view data, bool& binary);

// Shared text helpers of the prescans.
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem);
bool is_space(char c);
// The next whitespace-separated word of `s` from `i` (advanced past it); false at the end.
bool next_word(std::string_view s, size_t& i, std::string_view& word);
// Splits `s` into whitespace-separated tokens, at most `max` of them (the rest is ignored).
int tokenize(std::string_view s, std::string_view* out, int max);
// The keyword of an OBJ or MTL line and the rest after it, split as OpenMesh's OBJ reader splits
// (so that every check sees the lines OpenMesh acts on): the line trimmed of " \t\r\n"; false
// when nothing is left, for a comment, or when it starts with another space character (\f, \v);
// the keyword runs to the first space character of any kind ("f\f1 2 3" is a face).
bool obj_keyword(std::string_view line, std::string_view& key, std::string_view& rest);
// Next line of `d` from `pos` (without the line break); advances `pos` past the break.
std::string_view next_line(std::string_view d, size_t& pos);
// At most `max` bytes of `s` for a message, every byte outside printable ASCII as '?' (messages
// become JSON in the worker, which must be valid UTF-8).
std::string excerpt(std::string_view s, size_t max);
bool parse_u64(std::string_view s, uint64_t& out);
// A coordinate OpenMesh will store as a finite float.
bool finite_float_token(std::string_view s);
// `count` records of at least `per` bytes each must fit in `remaining`; consumes them.
void require_bytes(const std::filesystem::path& path, uint64_t count, uint64_t per,
                   uint64_t& remaining, std::string_view what);

}  // namespace stipple::mesh_input
