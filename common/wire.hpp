#pragma once
/// Checks an LCM datagram against its message type's layout before anything decodes it, so
/// that no byte sequence can make a decoder throw, allocate without bound or crash
/// (docs/protocol.md, "Malformed messages"). The layouts are read from lcmtypes/*.lcm, built
/// into the program at configure time, so they cannot drift from the generated code (a test
/// compares each layout's encoded size with LCM's getEncodedSize()).
///
/// A datagram is well formed when:
/// - it starts with the type's 8-byte fingerprint;
/// - every string's length (which counts its NUL) is in [1, bytes left], and its last byte is
///   NUL and its only NUL;
/// - every array's size (a field's value, or a constant) is >= 0 and its elements fit in the
///   bytes left;
/// - every double (and float) is finite (or NaN, in a field marked "NaN allowed");
/// - the fields use up exactly the datagram's bytes.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gleb::wire {

/// One field of a message type: `type name[dim][dim]...;` in the .lcm file.
struct Field {
  std::string type;  ///< int8_t, int16_t, int32_t, int64_t, float, double, string,
                     ///< boolean, byte
  std::string name;
  std::vector<std::string> dims;  ///< each a number or an earlier integer field's name
  /// Its line in the .lcm file has the comment "NaN allowed" (a protocol sentinel, e.g. the
  /// beam energies a node does not compute): NaN passes the check, infinities do not.
  bool nan_allowed = false;
};

/// The layouts of every gleb message type, by type name ("beam_state_t"). Parsed once from
/// the embedded .lcm text; throws std::logic_error on a construct it does not support
/// (nested structs), which a unit test would catch at once.
const std::vector<Field>& Layout(const std::string& type);

/// "" if `data` is a well-formed encoding of `type` with fingerprint `hash`, else why not
/// ("string 'run_id' has length -1 but 3 bytes are left", ...). Never throws on any input.
std::string Check(const std::string& type, int64_t hash, const uint8_t* data, size_t size);

/// The text of every embedded .lcm file (for the tests).
const char* EmbeddedSchema();

}  // namespace gleb::wire
