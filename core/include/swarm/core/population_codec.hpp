// Compact binary form of an XCS population, with a format version and a
// CRC-32, for saving learned rules and loading them on the robot or in sim.
// Pure byte buffers: core does no file I/O. A buffer that is truncated,
// corrupt, from another format version or for a learner of another shape is
// rejected with a message and the learner is left unchanged.
//
// Layout (version 1, every integer and double little-endian, doubles IEEE 754):
//   0   8  magic "SWXCSPOP"
//   8   2  version (1)
//   10  2  condition words W (64-bit words per condition)
//   12  2  condition length L (bits)
//   14  2  number of actions
//   16  2  policy parameters per classifier K
//   18  2  reserved, 0
//   20  4  classifier count n
//   24  8  learner time (explore steps)
//   32     n records: W value words, W care words, u32 action, f64 prediction,
//          f64 error, f64 fitness, u32 numerosity, u32 experience,
//          u64 time stamp, f64 action-set size, K f64 policy parameters
//   end-4  4 CRC-32 of every byte before it
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "swarm/core/crc32.hpp"

namespace swarm::core {

inline constexpr std::uint16_t kPopulationFormatVersion = 1;
inline constexpr std::size_t kPopulationHeaderBytes = 32;
inline constexpr char kPopulationMagic[8] = {'S', 'W', 'X', 'C', 'S', 'P', 'O', 'P'};

namespace detail {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void u16(std::uint16_t v) { unsigned_bytes(v, 2); }
  void u32(std::uint32_t v) { unsigned_bytes(v, 4); }
  void u64(std::uint64_t v) { unsigned_bytes(v, 8); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void raw(const char* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      out_.push_back(static_cast<std::uint8_t>(p[i]));
  }

 private:
  void unsigned_bytes(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i)
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>& out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> in) : in_(in) {}
  std::uint16_t u16() { return static_cast<std::uint16_t>(unsigned_bytes(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(unsigned_bytes(4)); }
  std::uint64_t u64() { return unsigned_bytes(8); }
  double f64() { return std::bit_cast<double>(u64()); }
  std::size_t offset() const { return offset_; }
  void skip(std::size_t n) { offset_ += n; }

 private:
  std::uint64_t unsigned_bytes(int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(in_[offset_ + static_cast<std::size_t>(i)]) << (8 * i);
    offset_ += static_cast<std::size_t>(n);
    return v;
  }
  std::span<const std::uint8_t> in_;
  std::size_t offset_ = 0;
};

// The opening the file formats here share: at least `minimum` bytes, an
// 8-byte magic, then the format version (u16). Empty when the buffer opens
// as a `what` file of `version` (`in` is then just after the version);
// otherwise why not.
inline std::string check_file_opening(std::span<const std::uint8_t> bytes, std::size_t minimum,
                                      const char (&magic)[8], std::uint16_t version,
                                      const char* what, ByteReader& in) {
  if (bytes.size() < minimum) {
    return "truncated: " + std::to_string(bytes.size()) + " bytes, a " + what + " needs at least " +
           std::to_string(minimum);
  }
  if (std::memcmp(bytes.data(), magic, sizeof magic) != 0)
    return std::string("not a ") + what + " file (bad magic)";
  in.skip(sizeof magic);
  const std::uint16_t found = in.u16();
  if (found != version) {
    return "unsupported format version " + std::to_string(found) + " (this build reads " +
           std::to_string(version) + ")";
  }
  return {};
}

}  // namespace detail

// Bytes of one record for a learner type.
template <class Learner>
constexpr std::size_t population_record_bytes() {
  constexpr std::size_t words = std::tuple_size_v<decltype(Learner::Condition::value)>;
  constexpr std::size_t policy =
      Learner::kPolicySize > 0 ? static_cast<std::size_t>(Learner::kPolicySize) : 0;
  // value and care words, action, prediction, error, fitness, numerosity,
  // experience, time stamp, action-set size, policy.
  return words * 16 + 4 + 8 + 8 + 8 + 4 + 4 + 8 + 8 + policy * 8;
}

// Serializes every live macroclassifier of `learner`.
template <class Learner>
std::vector<std::uint8_t> save_population(const Learner& learner) {
  constexpr std::size_t words = std::tuple_size_v<decltype(Learner::Condition::value)>;
  const auto& p = learner.parameters();
  std::uint32_t count = 0;
  learner.for_each_classifier([&](std::uint32_t, const auto&) { ++count; });
  std::vector<std::uint8_t> bytes;
  bytes.reserve(kPopulationHeaderBytes + count * population_record_bytes<Learner>() + 4);
  detail::ByteWriter out(bytes);
  out.raw(kPopulationMagic, sizeof kPopulationMagic);
  out.u16(kPopulationFormatVersion);
  out.u16(static_cast<std::uint16_t>(words));
  out.u16(static_cast<std::uint16_t>(p.condition_length));
  out.u16(static_cast<std::uint16_t>(p.number_of_actions));
  out.u16(static_cast<std::uint16_t>(Learner::kPolicySize));
  out.u16(0);
  out.u32(count);
  out.u64(learner.time());
  learner.for_each_classifier([&](std::uint32_t, const auto& c) {
    for (std::size_t w = 0; w < words; ++w)
      out.u64(c.condition.value[w]);
    for (std::size_t w = 0; w < words; ++w)
      out.u64(c.condition.care[w]);
    out.u32(static_cast<std::uint32_t>(c.action));
    out.f64(c.prediction);
    out.f64(c.error);
    out.f64(c.fitness);
    out.u32(c.numerosity);
    out.u32(c.experience);
    out.u64(c.time_stamp);
    out.f64(c.action_set_size);
    for (int k = 0; k < Learner::kPolicySize; ++k)
      out.f64(c.policy[k]);
  });
  out.u32(crc32(bytes));
  return bytes;
}

struct PopulationLoadResult {
  std::string error;  // empty on success
  std::size_t macro_classifiers = 0;
  std::size_t micro_classifiers = 0;
  explicit operator bool() const noexcept { return error.empty(); }
};

// Validates the whole buffer first; only then replaces the learner's
// population (and time) with it. On any error the learner is unchanged.
template <class Learner>
PopulationLoadResult load_population(Learner& learner, std::span<const std::uint8_t> bytes) {
  using Init = typename Learner::Init;
  constexpr std::size_t words = std::tuple_size_v<decltype(Learner::Condition::value)>;
  constexpr std::size_t record = population_record_bytes<Learner>();
  const auto& p = learner.parameters();
  PopulationLoadResult result;
  auto fail = [&](std::string message) {
    result.error = std::move(message);
    return result;
  };
  detail::ByteReader in(bytes);
  if (std::string why =
          detail::check_file_opening(bytes, kPopulationHeaderBytes + 4, kPopulationMagic,
                                     kPopulationFormatVersion, "population", in);
      !why.empty())
    return fail(std::move(why));
  const std::uint16_t file_words = in.u16();
  const std::uint16_t length = in.u16();
  const std::uint16_t actions = in.u16();
  const std::uint16_t policy = in.u16();
  in.skip(2);
  const std::uint32_t count = in.u32();
  const std::uint64_t time = in.u64();
  const std::size_t expected_size = kPopulationHeaderBytes + std::size_t{count} * record + 4;
  if (file_words != words || policy != Learner::kPolicySize) {
    return fail("classifier shape differs: file has " + std::to_string(file_words) +
                " condition words and " + std::to_string(policy) +
                " policy parameters, the learner " + std::to_string(words) + " and " +
                std::to_string(Learner::kPolicySize));
  }
  if (bytes.size() != expected_size) {
    return fail((bytes.size() < expected_size ? "truncated: " : "trailing bytes: ") +
                std::to_string(bytes.size()) + " bytes, " + std::to_string(count) +
                " classifiers need " + std::to_string(expected_size));
  }
  if (!crc32_trailer_matches(bytes))
    return fail("checksum mismatch (corrupt file)");
  if (length != p.condition_length || actions != p.number_of_actions) {
    return fail("learner mismatch: file has condition length " + std::to_string(length) + " and " +
                std::to_string(actions) + " actions, the learner " +
                std::to_string(p.condition_length) + " and " + std::to_string(p.number_of_actions));
  }
  if (count > Learner::kCapacity) {
    return fail(std::to_string(count) + " classifiers exceed the capacity " +
                std::to_string(Learner::kCapacity));
  }
  // First pass: validate every record without touching the learner.
  const std::size_t first_record = in.offset();
  std::uint64_t micro = 0;
  typename Learner::Condition condition;
  for (std::uint32_t r = 0; r < count; ++r) {
    // Built only for a message: a valid file costs no string per record.
    const auto where = [r] { return "classifier " + std::to_string(r) + ": "; };
    for (std::size_t w = 0; w < words; ++w)
      condition.value[w] = in.u64();
    for (std::size_t w = 0; w < words; ++w)
      condition.care[w] = in.u64();
    const std::uint32_t action = in.u32();
    const double prediction = in.f64();
    const double error = in.f64();
    const double fitness = in.f64();
    const std::uint32_t numerosity = in.u32();
    in.skip(4);  // experience: any value is valid
    const std::uint64_t time_stamp = in.u64();
    const double action_set_size = in.f64();
    if (!condition.is_canonical(length))
      return fail(where() + "condition bits outside its length or care mask");
    if (action >= actions)
      return fail(where() + "action " + std::to_string(action) + " out of range");
    if (!std::isfinite(prediction) || !std::isfinite(error) || !std::isfinite(fitness) ||
        !std::isfinite(action_set_size)) {
      return fail(where() + "NaN or infinite number");
    }
    if (error < 0.0 || fitness < 0.0 || fitness > 1.0 + 1e-9 || action_set_size < 0.0) {
      return fail(where() + "error, fitness or action-set size out of range");
    }
    if (numerosity == 0)
      return fail(where() + "numerosity 0");
    if (time_stamp > time)
      return fail(where() + "time stamp after the learner time");
    for (int k = 0; k < Learner::kPolicySize; ++k) {
      if (!std::isfinite(in.f64()))
        return fail(where() + "NaN or infinite policy parameter");
    }
    micro += numerosity;
  }
  if (micro > p.population_size) {
    return fail(std::to_string(micro) +
                " micro-classifiers exceed N = " + std::to_string(p.population_size));
  }
  // Second pass: replace the population.
  learner.clear_population(time);
  detail::ByteReader again(bytes);
  again.skip(first_record);
  for (std::uint32_t r = 0; r < count; ++r) {
    Init init;
    for (std::size_t w = 0; w < words; ++w)
      init.condition.value[w] = again.u64();
    for (std::size_t w = 0; w < words; ++w)
      init.condition.care[w] = again.u64();
    init.action = static_cast<int>(again.u32());
    init.prediction = again.f64();
    init.error = again.f64();
    init.fitness = again.f64();
    init.numerosity = again.u32();
    init.experience = again.u32();
    init.time_stamp = again.u64();
    init.action_set_size = again.f64();
    for (int k = 0; k < Learner::kPolicySize; ++k)
      init.policy[k] = again.f64();
    learner.add_classifier(init);
  }
  result.macro_classifiers = count;
  result.micro_classifiers = static_cast<std::size_t>(micro);
  return result;
}

}  // namespace swarm::core
