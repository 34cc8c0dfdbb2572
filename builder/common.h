// Shared vocabulary of the builder: small vector types, bounding boxes, the Result/Error type of every
// stage that can fail on bad input, and the Progress interface long stages report through.
#pragma once

#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace mcgim {

struct Vec2 {
  double x = 0, y = 0;
  double& operator[](int i) { return i == 0 ? x : y; }
  double operator[](int i) const { return i == 0 ? x : y; }
};
inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
inline Vec2 operator*(double s, Vec2 a) { return {a.x * s, a.y * s}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
// z of the 3D cross product: twice the signed area of the triangle (0, a, b).
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

struct Vec3 {
  double x = 0, y = 0, z = 0;
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  Vec3& operator+=(Vec3 b) {
    x += b.x;
    y += b.y;
    z += b.z;
    return *this;
  }
  Vec3& operator-=(Vec3 b) {
    x -= b.x;
    y -= b.y;
    z -= b.z;
    return *this;
  }
  Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  bool operator==(const Vec3&) const = default;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator/(Vec3 a, double s) { return {a.x / s, a.y / s, a.z / s}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double length2(Vec3 a) { return dot(a, a); }
inline double length(Vec3 a) { return std::sqrt(dot(a, a)); }
// Unit vector, or the zero vector for a zero input.
inline Vec3 normalize(Vec3 a) {
  double l = length(a);
  return l > 0 ? a / l : Vec3{};
}
inline bool isFinite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

struct Box3 {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()};
  void add(Vec3 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  bool empty() const { return lo.x > hi.x; }
  Vec3 extent() const { return empty() ? Vec3{} : hi - lo; }
  Vec3 center() const { return (lo + hi) * 0.5; }
  // The length scale every tolerance of the project is relative to.
  double diagonal() const { return length(extent()); }
};

// Why a stage refused its input. Exit codes: BadUsage/BadInput/Budget -> 2, the rest -> 1.
enum class ErrorCode { BadUsage, BadInput, Budget, Topology, Io, Vulkan, Internal };

struct Error {
  ErrorCode code = ErrorCode::Internal;
  std::string message;  // one line; names the file when there is one: "horse.ply: truncated vertex data"
  // Budget errors of sample and zipper: the charts at fault and what build may try against them (§4.4).
  // Final: the message already states the budget needed (too many charts for the budget), nothing to search.
  enum class Remedy { None, Enlarge, Split, Final };
  std::vector<uint32_t> charts;
  Remedy remedy = Remedy::None;  // Enlarge: too coarse at their scale; Split: sampled across a uv gap at any scale
  // Budget errors that name the smallest budget found to fit (0: none); the message then ends with
  // smallestBudgetClause(smallest_budget).
  size_t smallest_budget = 0;
};

inline int exitCode(ErrorCode c) {
  switch (c) {
    case ErrorCode::BadUsage:
    case ErrorCode::BadInput:
    case ErrorCode::Budget:
      return 2;
    default:
      return 1;
  }
}

// `message` made one line: control bytes (e.g. from a corrupt file's own names) become '?', and it is cut at
// 400 characters. UTF-8 (file names) is kept.
inline std::string oneLine(std::string message) {
  if (message.size() > 400) message = message.substr(0, 397) + "...";
  for (char& c : message)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
  return message;
}

inline Error makeError(ErrorCode code, std::string message) {
  return Error{code, oneLine(std::move(message)), {}, Error::Remedy::None};
}
inline std::string smallestBudgetClause(size_t budget) {
  return "; the smallest budget that fits is " + std::to_string(budget);
}
// A Budget error whose `why` is completed with the smallest budget that fits.
inline Error makeBudgetError(const std::string& why, size_t smallest_budget) {
  Error e = makeError(ErrorCode::Budget, why + smallestBudgetClause(smallest_budget));
  e.smallest_budget = smallest_budget;
  return e;
}
// The message without its smallest-budget clause (the whole message when it names none or was cut short).
inline std::string withoutSmallestBudget(const Error& e) {
  const std::string clause = e.smallest_budget > 0 ? smallestBudgetClause(e.smallest_budget) : std::string();
  if (clause.empty() || !e.message.ends_with(clause)) return e.message;
  return e.message.substr(0, e.message.size() - clause.size());
}
inline Error makeError(ErrorCode code, std::string message, std::vector<uint32_t> charts,
                       Error::Remedy remedy = Error::Remedy::Enlarge) {
  return Error{code, oneLine(std::move(message)), std::move(charts), remedy};
}

// FNV-1a, 64 bits (FNV's offset basis and prime): `bytes` folded into the running hash `h`, so that feeding a
// text in pieces gives the hash of the whole. For change detection and cache keys, not against a deliberate
// collision.
constexpr uint64_t kFnv1aOffset = 14695981039346656037ull;
constexpr uint64_t kFnv1aPrime = 1099511628211ull;
// The start the mesh caches (meshCachePath) and charts_id hash from instead of kFnv1aOffset (of which it is a
// digit short): kept, so that the caches and chains written so far keep their keys.
constexpr uint64_t kLegacyFnvOffset = 1469598103934665603ull;
inline uint64_t fnv1a64(std::string_view bytes, uint64_t h = kFnv1aOffset) {
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= kFnv1aPrime;
  }
  return h;
}
// `value` as 16 lower-case hexadecimal digits.
inline std::string hex64(uint64_t value) {
  std::string out(16, '0');
  for (int k = 15; k >= 0; --k, value >>= 4) out[size_t(k)] = "0123456789abcdef"[value & 0xF];
  return out;
}

// Value or Error. Access to the wrong alternative is a broken invariant (assert).
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}
  Result(Error error) : v_(std::move(error)) {}
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const Error& error() const {
    assert(!ok());
    return std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

struct Ok {};
using Status = Result<Ok>;
inline Status okStatus() { return Status(Ok{}); }

// Progress of long work: the CLI prints it as a bar, the viewer shows it in its window.
// Implementations must be cheap; stages call update() at most a few hundred times.
class Progress {
 public:
  virtual ~Progress() = default;
  virtual void stage(std::string_view /*name*/) {}
  virtual void update(double /*fraction in [0,1]*/) {}
  virtual bool cancelled() const { return false; }
};
// A Progress that ignores everything; stages take `Progress&` and default to this.
Progress& nullProgress();

// A new file at PATH, written as PATH.tmp-XXXXXX next to it and renamed to PATH by commit(): PATH is either the
// whole new file or untouched. The temporary file is removed unless committed. Errors: ErrorCode::Io
// "PATH: problem".
class AtomicFile {
 public:
  static Result<AtomicFile> create(const std::string& path);
  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile();
  // The temporary file, for writers that open files themselves (closed by commit: write to it before).
  const std::string& temporaryPath() const { return tmp_; }
  Status write(std::string_view bytes);
  Status commit();

 private:
  AtomicFile() = default;
  std::string path_, tmp_;
  int fd_ = -1;
};

// `bytes` written to PATH through an AtomicFile.
Status writeFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace mcgim
