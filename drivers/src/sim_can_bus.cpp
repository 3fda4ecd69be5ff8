#include "swarm/drivers/sim_can_bus.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <pthread.h>
#include <sys/epoll.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "swarm/drivers/socketcan_port.hpp"

namespace swarm::drivers {
namespace {

constexpr std::uint64_t kBusMagic = 0x314e4143'4d525753ULL;  // "SWRMCAN1"
constexpr std::uint32_t kBusLayoutVersion = 3;               // 3: the joined locks
constexpr std::uint32_t kMaxTxQueueFrames = 64;
// Byte-range locks past the mapping, one byte a slot in each range: the
// claim lock (held from the moment a node takes the slot) and the joined
// lock (held once it reads the bus). The kernel drops both when the holder
// dies, so a killed node leaves no live slot behind; the joined lock is what
// other nodes check, so a slot being taken over is not live before its new
// node has its cursor (its in_use, left set by a killed node, says nothing).
constexpr off_t kNodeLockBase = 1 << 20;
constexpr off_t kJoinedLockBase = kNodeLockBase + 4096;
static_assert(kSimBusNodes <= 4096);
constexpr std::int64_t kWatchdogNs = 100'000'000;  // see State::arm_watchdog

static_assert(std::atomic_ref<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic_ref<std::uint32_t>::is_always_lock_free);

// Shared memory: plain integers accessed through std::atomic_ref, so that the
// layout is the same in every process and no constructor runs on the mapping.
struct alignas(64) SharedNode {
  std::uint32_t in_use;        // 1 from its node's join to its close (a killed node leaves 1)
  std::uint32_t armed;         // 1: the node is about to sleep; wake it
  std::uint64_t generation;    // +1 per join
  std::int64_t bus_off_until;  // CLOCK_MONOTONIC ns of the injected bus-off's end
  std::uint64_t bus_off_serial;
  std::int64_t tx_due[kMaxTxQueueFrames];  // due times of its last frames (bit-rate model)
  std::uint32_t tx_next;
  std::int32_t pid;
  char label[kSimNodeLabelLength];
};

struct alignas(64) SharedFrame {
  std::uint64_t state;  // 2*seq+1 while written, 2*seq+2 once published
  std::uint64_t words[2];
  std::int64_t timestamp_ns;  // CLOCK_REALTIME
  std::int64_t due_ns;        // CLOCK_MONOTONIC: reaches readers then (0: at once)
  std::uint64_t origin;       // node slot | generation << 8
};

struct SharedBus {
  std::uint64_t magic;
  std::uint32_t version;
  std::uint32_t frame_capacity;
  std::uint32_t node_capacity;
  std::uint32_t reserved;
  pthread_mutex_t write_lock;
  // Written under write_lock (head also read by every reader).
  alignas(64) std::uint64_t head;
  std::uint64_t rng_state;
  std::int64_t wire_free_at;
  // The model, written under write_lock, read atomically.
  std::uint32_t bitrate;
  std::uint32_t tx_queue_frames;
  std::uint64_t drop_threshold;     // probability * 2^53
  std::uint64_t corrupt_threshold;  // probability * 2^53
  std::uint64_t seed;
  std::int64_t model_since;
  // Statistics.
  std::uint64_t delivered;
  std::uint64_t dropped;
  std::uint64_t corrupted;
  std::uint64_t refused_busy;
  std::uint64_t refused_bus_off;
  std::uint64_t busy_ns;
  SharedNode nodes[kSimBusNodes];
  SharedFrame frames[kSimBusFrames];
};

template <typename T>
T load(const T& field, std::memory_order order = std::memory_order_acquire) noexcept {
  return std::atomic_ref<T>(const_cast<T&>(field)).load(order);
}
template <typename T>
void store(T& field, T value, std::memory_order order = std::memory_order_release) noexcept {
  std::atomic_ref<T>(field).store(value, order);
}
template <typename T>
T fetch_add(T& field, T value) noexcept {
  return std::atomic_ref<T>(field).fetch_add(value, std::memory_order_acq_rel);
}

std::int64_t clock_ns(clockid_t clock) noexcept {
  timespec now{};
  clock_gettime(clock, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}
std::int64_t monotonic_ns() noexcept {
  return clock_ns(CLOCK_MONOTONIC);
}
std::int64_t realtime_ns() noexcept {
  return clock_ns(CLOCK_REALTIME);
}

std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31U);
}

std::uint64_t probability_threshold(double probability) noexcept {
  return static_cast<std::uint64_t>(std::ldexp(std::clamp(probability, 0.0, 1.0), 53));
}
double threshold_probability(std::uint64_t threshold) noexcept {
  return std::ldexp(static_cast<double>(threshold), -53);
}

bool valid_name_character(char c) noexcept {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

std::string errno_text(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

bool make_directories(const std::string& path) {
  for (std::size_t at = 1; at <= path.size(); ++at) {
    if (at != path.size() && path[at] != '/')
      continue;
    const std::string prefix = path.substr(0, at);
    if (::mkdir(prefix.c_str(), 0700) != 0 && errno != EEXIST)
      return false;
  }
  return true;
}

// The write lock of a slot's byte in the range at `base`.
struct flock slot_lock(off_t base, std::size_t slot) noexcept {
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  lock.l_start = base + static_cast<off_t>(slot);
  lock.l_len = 1;
  return lock;
}

// Takes the slot's lock in the range at `base`; false if another holds it.
bool lock_node_slot(int fd, off_t base, std::size_t slot) noexcept {
  struct flock lock = slot_lock(base, slot);
  return ::fcntl(fd, F_OFD_SETLK, &lock) == 0;
}

// Whether another process's node has joined the slot (holds its joined lock).
bool node_slot_alive(int fd, std::size_t slot) noexcept {
  struct flock lock = slot_lock(kJoinedLockBase, slot);
  if (::fcntl(fd, F_OFD_GETLK, &lock) != 0)
    return false;
  return lock.l_type != F_UNLCK;
}

void drain(int fd) noexcept {
  std::array<char, 64> sink{};
  while (::read(fd, sink.data(), sink.size()) > 0) {
  }
}

}  // namespace

std::string validate(const SimBusModel& model) {
  if (model.bitrate != 0 && (model.bitrate < 10'000 || model.bitrate > 1'000'000)) {
    return "bitrate must be 0 (no timing model) or 10000..1000000 bit/s, got " +
           std::to_string(model.bitrate);
  }
  if (model.tx_queue_frames < 1 || model.tx_queue_frames > kMaxTxQueueFrames) {
    return "txqueue must be 1.." + std::to_string(kMaxTxQueueFrames) + " frames, got " +
           std::to_string(model.tx_queue_frames);
  }
  if (!(model.drop_probability >= 0.0 && model.drop_probability <= 1.0)) {
    return "drop must be a probability in [0, 1], got " + std::to_string(model.drop_probability);
  }
  if (!(model.corrupt_probability >= 0.0 && model.corrupt_probability <= 1.0)) {
    return "corrupt must be a probability in [0, 1], got " +
           std::to_string(model.corrupt_probability);
  }
  return {};
}

std::uint32_t frame_bits_on_wire(const can_frame& frame) noexcept {
  // Bits subject to stuffing: SOF, arbitration, control, data and CRC;
  // then CRC delimiter, ACK, EOF (10 bits) and the 3-bit interframe space.
  const bool extended = (frame.can_id & CAN_EFF_FLAG) != 0;
  const bool remote = (frame.can_id & CAN_RTR_FLAG) != 0;
  const std::uint32_t data_bits = remote ? 0U : 8U * std::min<std::uint32_t>(frame.can_dlc, 8U);
  const std::uint32_t stuffed_region = (extended ? 54U : 34U) + data_bits;
  const std::uint32_t worst_stuffing = (stuffed_region - 1U) / 4U;
  return stuffed_region + worst_stuffing + 13U;
}

double SimBusStatistics::load(std::int64_t now_ns) const noexcept {
  const std::int64_t elapsed = now_ns - model_since_ns;
  if (elapsed <= 0)
    return 0.0;
  return std::min(1.0, static_cast<double>(busy_ns) / static_cast<double>(elapsed));
}

std::string sim_bus_directory() {
  if (const char* configured = std::getenv("SWARM_CAN_SIM_DIR");
      configured != nullptr && *configured != '\0') {
    return configured;
  }
  struct stat info {};
  if (::stat("/dev/shm", &info) == 0 && S_ISDIR(info.st_mode))
    return "/dev/shm/swarm-can-" + std::to_string(::getuid());
  return "/tmp/swarm-can-" + std::to_string(::getuid());
}

struct SimCanPort::State {
  std::string name;
  std::string directory;
  std::string label;
  CanPortOptions options;
  std::array<can_filter, kMaxCanFilters> filters{};
  std::size_t filter_count = 0;
  int bus_fd = -1;
  SharedBus* bus = nullptr;
  std::size_t slot = 0;
  bool slot_claimed = false;  // `slot` is this node's (else nothing of the bus is touched)
  std::uint64_t origin = 0;
  std::array<int, kSimBusNodes> wake_fds{};  // every slot's FIFO, opened read-write
  int timer_fd = -1;
  int epoll_fd = -1;
  bool timer_set = false;
  std::uint64_t cursor = 0;
  std::uint64_t bus_off_serial_seen = 0;
  bool in_bus_off = false;
  CanPortCounters counters;
  BusState state = BusState::kErrorActive;
  int last_errno = 0;

  State() { wake_fds.fill(-1); }
  ~State() {
    if (bus != nullptr) {
      if (slot_claimed) {
        SharedNode& node = bus->nodes[slot];
        store(node.armed, 0U, std::memory_order_seq_cst);
        store(node.in_use, 0U, std::memory_order_seq_cst);
      }
      ::munmap(bus, sizeof(SharedBus));
    }
    for (const int fd : wake_fds) {
      if (fd >= 0)
        ::close(fd);
    }
    if (timer_fd >= 0)
      ::close(timer_fd);
    if (epoll_fd >= 0)
      ::close(epoll_fd);
    if (bus_fd >= 0)
      ::close(bus_fd);  // releases the node slot's claim and joined locks
  }
  State(const State&) = delete;
  State& operator=(const State&) = delete;

  [[nodiscard]] SharedNode& node() const noexcept { return bus->nodes[slot]; }

  void arm_timer(std::int64_t due_ns) noexcept {
    itimerspec when{};
    when.it_value.tv_sec = static_cast<time_t>(due_ns / 1'000'000'000);
    when.it_value.tv_nsec = static_cast<long>(due_ns % 1'000'000'000);
    if (::timerfd_settime(timer_fd, TFD_TIMER_ABSTIME, &when, nullptr) == 0)
      timer_set = true;
  }
  // Empties the node's FIFO and an expired timer before the node says it
  // is about to sleep. The FIFO is read to EAGAIN: a byte from a writer
  // that raced a join, a leave or this very call must not keep the poll
  // descriptor readable for ever.
  void consume_wakeups() noexcept {
    drain(wake_fds[slot]);
    if (timer_set) {
      std::uint64_t expirations = 0;
      if (::read(timer_fd, &expirations, sizeof expirations) > 0)
        timer_set = false;
    }
  }
  // A node about to sleep keeps a timer running (kWatchdogNs), so that a
  // wake-up lost to a writer killed between taking the node's `armed` flag
  // and writing its byte costs at most that long.
  void arm_watchdog() noexcept {
    if (!timer_set)
      arm_timer(monotonic_ns() + kWatchdogNs);
  }
  void wake(std::size_t target) const noexcept {
    SharedNode& peer = bus->nodes[target];
    // Sequentially consistent, pairing with the reader's store of `armed`
    // and load of head (a Dekker pair: one of the two sees the other).
    if (load(peer.armed, std::memory_order_seq_cst) == 0U)
      return;
    if (std::atomic_ref<std::uint32_t>(peer.armed).exchange(0U, std::memory_order_seq_cst) == 0U)
      return;
    const char byte = 1;
    (void)!::write(wake_fds[target], &byte, 1);
  }
  void wake_others() const noexcept {
    for (std::size_t other = 0; other < kSimBusNodes; ++other) {
      if (other == slot && !options.receive_own_frames)
        continue;
      if (load(bus->nodes[other].in_use, std::memory_order_seq_cst) != 0U)
        wake(other);
    }
  }
};

SimCanPort::SimCanPort(std::unique_ptr<State> state) : state_(std::move(state)) {}
SimCanPort::~SimCanPort() = default;

static std::string parse_uri_into(std::string_view rest, std::string& name,
                                  SimCanPortSettings& settings) {
  const auto question = rest.find('?');
  name = std::string(rest.substr(0, question));
  if (name.empty() || name.size() > kSimBusNameLength || name.front() == '.' ||
      !std::all_of(name.begin(), name.end(), valid_name_character)) {
    return "bus name '" + name + "' must be 1 to " + std::to_string(kSimBusNameLength) +
           " characters of A-Z a-z 0-9 _ - . and not start with '.'";
  }
  if (question == std::string_view::npos)
    return {};
  std::string_view query = rest.substr(question + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    const auto equals = pair.find('=');
    if (equals == std::string_view::npos)
      return "query item '" + std::string(pair) + "' is not key=value";
    const std::string_view key = pair.substr(0, equals);
    const std::string_view value = pair.substr(equals + 1);
    const auto bad_value = [&] {
      return "bad value '" + std::string(value) + "' for " + std::string(key);
    };
    const auto parse_unsigned = [&](auto& field) -> bool {
      const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), field);
      return error == std::errc{} && end == value.data() + value.size() && !value.empty();
    };
    const auto parse_probability = [&](double& field) -> bool {
      const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), field);
      return error == std::errc{} && end == value.data() + value.size() && !value.empty();
    };
    if (key == "node") {
      if (value.empty() || value.size() >= kSimNodeLabelLength ||
          !std::all_of(value.begin(), value.end(), valid_name_character)) {
        return "node label '" + std::string(value) + "' must be 1 to " +
               std::to_string(kSimNodeLabelLength - 1) + " characters of A-Z a-z 0-9 _ - .";
      }
      settings.label = std::string(value);
      continue;
    }
    bool parsed = false;
    if (key == "bitrate") {
      parsed = parse_unsigned(settings.model.bitrate);
    } else if (key == "txqueue") {
      parsed = parse_unsigned(settings.model.tx_queue_frames);
    } else if (key == "drop") {
      parsed = parse_probability(settings.model.drop_probability);
    } else if (key == "corrupt") {
      parsed = parse_probability(settings.model.corrupt_probability);
    } else if (key == "seed") {
      parsed = parse_unsigned(settings.model.seed);
    } else {
      return "unknown key '" + std::string(key) +
             "' (known: node, bitrate, txqueue, drop, corrupt, seed)";
    }
    if (!parsed)
      return bad_value();
    settings.apply_model = true;
  }
  if (settings.apply_model) {
    if (std::string error = validate(settings.model); !error.empty())
      return error;
  }
  return {};
}

// Parses into copies and changes the caller's name and settings only when
// the whole URI is valid: bad input changes no state.
std::string SimCanPort::parse_uri(std::string_view rest, std::string& name,
                                  SimCanPortSettings& settings) {
  std::string parsed_name;
  SimCanPortSettings parsed = settings;
  std::string error = parse_uri_into(rest, parsed_name, parsed);
  if (error.empty()) {
    name = std::move(parsed_name);
    settings = std::move(parsed);
  }
  return error;
}

SimCanPort::OpenResult SimCanPort::open(std::string_view name, const CanPortOptions& options,
                                        const SimCanPortSettings& settings) {
  OpenResult result;
  {
    std::string checked_name;
    SimCanPortSettings ignored;
    if (std::string error = parse_uri(name, checked_name, ignored);
        !error.empty() || checked_name != name) {
      result.error = "sim bus: " +
                     (error.empty() ? "bus name '" + std::string(name) + "' has a query" : error);
      return result;
    }
  }
  if (options.filters.size() > kMaxCanFilters) {
    result.error = "sim bus: at most " + std::to_string(kMaxCanFilters) + " id filters, got " +
                   std::to_string(options.filters.size());
    return result;
  }
  if (settings.label.size() >= kSimNodeLabelLength) {
    result.error = "sim bus: node label longer than " + std::to_string(kSimNodeLabelLength - 1);
    return result;
  }
  if (settings.apply_model) {
    if (std::string error = validate(settings.model); !error.empty()) {
      result.error = "sim bus: " + error;
      return result;
    }
  }
  auto state = std::make_unique<State>();
  state->name = std::string(name);
  state->directory = settings.directory.empty() ? sim_bus_directory() : settings.directory;
  state->label = settings.label;
  state->options = options;
  state->filter_count = options.filters.size();
  std::copy(options.filters.begin(), options.filters.end(), state->filters.begin());
  state->options.filters = std::span<const can_filter>(state->filters.data(), state->filter_count);

  if (!make_directories(state->directory)) {
    result.error = errno_text("sim bus: cannot create directory " + state->directory, errno);
    return result;
  }
  const std::string bus_path = state->directory + "/" + state->name + ".bus";
  state->bus_fd = ::open(bus_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (state->bus_fd < 0) {
    result.error = errno_text("sim bus: cannot open " + bus_path, errno);
    return result;
  }
  // Creation and joining are serialised by a whole-file lock, which the
  // kernel drops if the holder dies.
  if (::flock(state->bus_fd, LOCK_EX) != 0) {
    result.error = errno_text("sim bus: cannot lock " + bus_path, errno);
    return result;
  }
  struct Unlock {
    int fd;
    ~Unlock() { ::flock(fd, LOCK_UN); }
  } unlock{state->bus_fd};
  struct stat info {};
  if (::fstat(state->bus_fd, &info) != 0) {
    result.error = errno_text("sim bus: cannot stat " + bus_path, errno);
    return result;
  }
  const bool create = info.st_size == 0;
  if (create) {
    if (::ftruncate(state->bus_fd, static_cast<off_t>(sizeof(SharedBus))) != 0) {
      result.error = errno_text("sim bus: cannot size " + bus_path, errno);
      return result;
    }
  } else if (static_cast<std::size_t>(info.st_size) != sizeof(SharedBus)) {
    result.error = "sim bus: " + bus_path + " has " + std::to_string(info.st_size) +
                   " bytes, this build's bus has " + std::to_string(sizeof(SharedBus)) +
                   " (made by another version; remove it when no node uses it)";
    return result;
  }
  void* mapping =
      ::mmap(nullptr, sizeof(SharedBus), PROT_READ | PROT_WRITE, MAP_SHARED, state->bus_fd, 0);
  if (mapping == MAP_FAILED) {
    result.error = errno_text("sim bus: cannot map " + bus_path, errno);
    return result;
  }
  state->bus = static_cast<SharedBus*>(mapping);
  SharedBus& bus = *state->bus;
  // A creator that died between sizing the file and publishing the magic
  // left a bus of the right size with no magic; under the whole-file lock,
  // nobody else can be using it: make it again.
  if (create || load(bus.magic) == 0) {
    std::memset(static_cast<void*>(&bus), 0, sizeof bus);
    pthread_mutexattr_t attributes;
    pthread_mutexattr_init(&attributes);
    pthread_mutexattr_setpshared(&attributes, PTHREAD_PROCESS_SHARED);
    pthread_mutexattr_setrobust(&attributes, PTHREAD_MUTEX_ROBUST);
    const int made = pthread_mutex_init(&bus.write_lock, &attributes);
    pthread_mutexattr_destroy(&attributes);
    if (made != 0) {
      result.error = errno_text("sim bus: cannot make the bus mutex", made);
      return result;
    }
    bus.version = kBusLayoutVersion;
    bus.frame_capacity = kSimBusFrames;
    bus.node_capacity = kSimBusNodes;
    bus.tx_queue_frames = SimBusModel{}.tx_queue_frames;
    bus.seed = SimBusModel{}.seed;
    bus.rng_state = bus.seed;
    bus.model_since = monotonic_ns();
    store(bus.magic, kBusMagic);
  } else if (load(bus.magic) != kBusMagic || bus.version != kBusLayoutVersion ||
             bus.frame_capacity != kSimBusFrames || bus.node_capacity != kSimBusNodes) {
    result.error = "sim bus: " + bus_path +
                   " is not a bus of this build's layout (remove it when no node uses it)";
    return result;
  }

  // Every slot's wake-up FIFO, opened read-write so that it never blocks
  // and never raises SIGPIPE, whoever is or is not listening on it.
  for (std::size_t slot = 0; slot < kSimBusNodes; ++slot) {
    const std::string fifo =
        state->directory + "/" + state->name + ".node" + std::to_string(slot) + ".wake";
    if (::mkfifo(fifo.c_str(), 0600) != 0 && errno != EEXIST) {
      result.error = errno_text("sim bus: cannot make " + fifo, errno);
      return result;
    }
    state->wake_fds[slot] = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (state->wake_fds[slot] < 0) {
      result.error = errno_text("sim bus: cannot open " + fifo, errno);
      return result;
    }
  }
  bool claimed = false;
  for (std::size_t slot = 0; slot < kSimBusNodes && !claimed; ++slot) {
    if (lock_node_slot(state->bus_fd, kNodeLockBase, slot)) {
      state->slot = slot;
      state->slot_claimed = true;
      claimed = true;
      // A node that died here left in_use set; it is not live until joined.
      store(bus.nodes[slot].in_use, 0U, std::memory_order_seq_cst);
    }
  }
  if (!claimed) {
    result.error =
        "sim bus: " + state->name + " already has " + std::to_string(kSimBusNodes) + " nodes";
    return result;
  }
  state->timer_fd = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  state->epoll_fd = ::epoll_create1(EPOLL_CLOEXEC);
  if (state->timer_fd < 0 || state->epoll_fd < 0) {
    result.error = errno_text("sim bus: cannot make the node's poll descriptor", errno);
    return result;
  }
  for (const int fd : {state->wake_fds[state->slot], state->timer_fd}) {
    epoll_event interest{};
    interest.events = EPOLLIN;
    interest.data.fd = fd;
    if (::epoll_ctl(state->epoll_fd, EPOLL_CTL_ADD, fd, &interest) != 0) {
      result.error = errno_text("sim bus: epoll_ctl", errno);
      return result;
    }
  }
  drain(state->wake_fds[state->slot]);  // a previous holder's wake-ups
  SharedNode& node = bus.nodes[state->slot];
  const std::uint64_t generation = load(node.generation) + 1;
  store(node.generation, generation);
  state->origin = state->slot | (generation << 8U);
  store(node.bus_off_until, std::int64_t{0});
  state->bus_off_serial_seen = load(node.bus_off_serial);
  store(node.tx_next, 0U);
  for (std::int64_t& due : node.tx_due)
    store(due, std::int64_t{0});
  node.pid = static_cast<std::int32_t>(::getpid());
  std::memset(node.label, 0, sizeof node.label);
  std::memcpy(node.label, state->label.data(), state->label.size());
  // The cursor first, then in use (writers wake it from here on; the
  // joined lock below makes it live to the others). A frame written in
  // between is the node's to read, but no writer woke it: it wakes itself,
  // so that a loop that polls before its first read does not sleep
  // through it.
  store(node.armed, 1U, std::memory_order_seq_cst);
  state->cursor = load(bus.head, std::memory_order_seq_cst);
  store(node.in_use, 1U, std::memory_order_seq_cst);
  if (load(bus.head, std::memory_order_seq_cst) != state->cursor) {
    const char byte = 1;
    (void)!::write(state->wake_fds[state->slot], &byte, 1);
  }
  // Joined: live to the other nodes from here on. Its holder held the claim
  // lock too, and both went when it closed or died.
  if (!lock_node_slot(state->bus_fd, kJoinedLockBase, state->slot)) {
    result.error = errno_text("sim bus: cannot mark node slot " + std::to_string(state->slot) +
                                  " of " + state->name + " joined",
                              errno);
    return result;
  }

  result.port = std::unique_ptr<SimCanPort>(new SimCanPort(std::move(state)));
  if (settings.apply_model)
    result.port->set_bus_model(settings.model);
  return result;
}

ReadStatus SimCanPort::read(ReceivedFrame& out) noexcept {
  State& s = *state_;
  SharedBus& bus = *s.bus;
  SharedNode& node = s.node();
  // Injected bus-off: report it, ignore the bus while it lasts, report the restart.
  const std::uint64_t serial = load(node.bus_off_serial);
  if (serial != s.bus_off_serial_seen) {
    s.bus_off_serial_seen = serial;
    if (!s.in_bus_off) {
      s.in_bus_off = true;
      s.state = BusState::kBusOff;
      s.arm_timer(load(node.bus_off_until));
      if (s.options.error_frames) {
        out.frame = make_bus_off_frame();
        out.timestamp_ns = realtime_ns();
        out.error = decode_error_frame(out.frame);
        ++s.counters.error_frames;
        return ReadStatus::kErrorFrame;
      }
    }
  }
  if (s.in_bus_off) {
    const std::int64_t now = monotonic_ns();
    const std::int64_t until = load(node.bus_off_until);
    // A bus-off controller hears nothing: what passes meanwhile is lost to it.
    const std::uint64_t head = load(bus.head, std::memory_order_seq_cst);
    s.counters.rx_lost += head - s.cursor;
    s.cursor = head;
    if (now < until) {
      s.consume_wakeups();
      s.arm_timer(until);
      return ReadStatus::kEmpty;
    }
    s.in_bus_off = false;
    s.state = BusState::kErrorActive;
    if (s.options.error_frames) {
      out.frame = make_restarted_frame();
      out.timestamp_ns = realtime_ns();
      out.error = decode_error_frame(out.frame);
      ++s.counters.error_frames;
      return ReadStatus::kErrorFrame;
    }
  }
  for (;;) {
    std::uint64_t head = load(bus.head, std::memory_order_seq_cst);
    if (s.cursor == head) {
      // About to report empty: arm, then look again so that a frame written
      // in between is not slept through (the writer stores head, then reads
      // armed; both sequentially consistent).
      s.consume_wakeups();
      store(node.armed, 1U, std::memory_order_seq_cst);
      head = load(bus.head, std::memory_order_seq_cst);
      if (s.cursor == head) {
        s.arm_watchdog();
        return ReadStatus::kEmpty;
      }
    }
    const SharedFrame& slot = bus.frames[s.cursor % kSimBusFrames];
    const std::uint64_t published = 2 * s.cursor + 2;
    const std::uint64_t before = load(slot.state);
    can_frame frame{};
    std::uint64_t words[2] = {load(slot.words[0], std::memory_order_relaxed),
                              load(slot.words[1], std::memory_order_relaxed)};
    const std::int64_t timestamp = load(slot.timestamp_ns, std::memory_order_relaxed);
    const std::int64_t due = load(slot.due_ns, std::memory_order_relaxed);
    const std::uint64_t origin = load(slot.origin, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    const std::uint64_t after = load(slot.state, std::memory_order_relaxed);
    if (before != published || after != published) {
      if (before > published || after > published) {
        // Lapped: a writer reused the slot. Skip to the oldest frame still held.
        const std::uint64_t oldest = head > kSimBusFrames ? head - kSimBusFrames + 1 : 0;
        const std::uint64_t next = std::max(s.cursor + 1, oldest);
        s.counters.rx_lost += next - s.cursor;
        s.cursor = next;
        continue;
      }
      return ReadStatus::kEmpty;  // not published yet (cannot happen below head)
    }
    if (due != 0) {
      const std::int64_t now = monotonic_ns();
      if (due > now) {
        // Still on the wire: wake when its transmission ends.
        s.consume_wakeups();
        s.arm_timer(due);
        return ReadStatus::kEmpty;
      }
    }
    ++s.cursor;
    if (origin == s.origin && !s.options.receive_own_frames)
      continue;
    std::memcpy(&frame, words, sizeof frame);
    if (!passes_filters(frame, s.options.filters))
      continue;
    out.frame = frame;
    out.timestamp_ns = timestamp;
    out.error = {};
    ++s.counters.frames_received;
    return ReadStatus::kFrame;
  }
}

WriteStatus SimCanPort::write(const can_frame& frame) noexcept {
  State& s = *state_;
  SharedBus& bus = *s.bus;
  SharedNode& node = s.node();
  if (!invalid_frame_reason(frame).empty()) {
    ++s.counters.tx_invalid;
    return WriteStatus::kInvalid;
  }
  const std::int64_t now = monotonic_ns();
  if (load(node.bus_off_until) > now) {
    ++s.counters.tx_bus_off;
    fetch_add(bus.refused_bus_off, std::uint64_t{1});
    return WriteStatus::kBusOff;
  }
  int locked = pthread_mutex_lock(&bus.write_lock);
  if (locked == EOWNERDEAD) {
    // A writer died holding the lock; head was not advanced past its
    // unfinished frame, so the bus is consistent.
    pthread_mutex_consistent(&bus.write_lock);
    locked = 0;
  }
  if (locked != 0) {
    s.last_errno = locked;
    ++s.counters.io_errors;
    return WriteStatus::kFailed;
  }
  std::int64_t due = 0;
  const std::uint32_t bitrate = bus.bitrate;
  if (bitrate != 0) {
    // Transmit queue: this node's frames still on the wire or waiting for it.
    const std::uint32_t queue = bus.tx_queue_frames;
    std::uint32_t waiting = 0;
    for (std::uint32_t i = 0; i < queue; ++i) {
      if (node.tx_due[i] > now)
        ++waiting;
    }
    if (waiting >= queue) {
      pthread_mutex_unlock(&bus.write_lock);
      ++s.counters.tx_busy;
      fetch_add(bus.refused_busy, std::uint64_t{1});
      return WriteStatus::kBusy;
    }
    const std::int64_t wire_ns =
        static_cast<std::int64_t>(frame_bits_on_wire(frame)) * 1'000'000'000 / bitrate;
    const std::int64_t start = std::max(now, bus.wire_free_at);
    due = start + wire_ns;
    bus.wire_free_at = due;
    node.tx_due[node.tx_next % queue] = due;
    node.tx_next = (node.tx_next + 1) % queue;
    fetch_add(bus.busy_ns, static_cast<std::uint64_t>(wire_ns));
  }
  can_frame sent = frame;
  const auto draw = [&] { return splitmix64(bus.rng_state) >> 11U; };
  if (bus.drop_threshold != 0 && draw() < bus.drop_threshold) {
    fetch_add(bus.dropped, std::uint64_t{1});
    pthread_mutex_unlock(&bus.write_lock);
    ++s.counters.frames_sent;  // the writer cannot tell: the frame left its controller
    return WriteStatus::kSent;
  }
  if (bus.corrupt_threshold != 0 && draw() < bus.corrupt_threshold) {
    const std::uint64_t bit = draw();
    if (sent.can_dlc > 0) {
      const auto index = static_cast<std::size_t>(bit % (std::uint64_t{8} * sent.can_dlc));
      sent.data[index / 8] = static_cast<std::uint8_t>(sent.data[index / 8] ^ (1U << (index % 8)));
    } else {
      sent.can_id ^= static_cast<canid_t>(1U << (bit % 11U));
    }
    fetch_add(bus.corrupted, std::uint64_t{1});
  }
  const std::uint64_t sequence = bus.head;
  SharedFrame& slot = bus.frames[sequence % kSimBusFrames];
  std::uint64_t words[2];
  std::memcpy(words, &sent, sizeof words);
  store(slot.state, 2 * sequence + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  store(slot.words[0], words[0], std::memory_order_relaxed);
  store(slot.words[1], words[1], std::memory_order_relaxed);
  store(slot.timestamp_ns, realtime_ns(), std::memory_order_relaxed);
  store(slot.due_ns, due, std::memory_order_relaxed);
  store(slot.origin, s.origin, std::memory_order_relaxed);
  store(slot.state, 2 * sequence + 2, std::memory_order_release);
  store(bus.head, sequence + 1, std::memory_order_seq_cst);
  fetch_add(bus.delivered, std::uint64_t{1});
  pthread_mutex_unlock(&bus.write_lock);
  ++s.counters.frames_sent;
  s.wake_others();
  return WriteStatus::kSent;
}

int SimCanPort::poll_fd() const noexcept {
  return state_->epoll_fd;
}
const CanPortCounters& SimCanPort::counters() const noexcept {
  return state_->counters;
}
BusState SimCanPort::bus_state() const noexcept {
  return state_->state;
}
int SimCanPort::last_errno() const noexcept {
  return state_->last_errno;
}
std::string_view SimCanPort::interface_name() const noexcept {
  return state_->name;
}
std::size_t SimCanPort::node_index() const noexcept {
  return state_->slot;
}

bool SimCanPort::set_bus_model(const SimBusModel& model) noexcept {
  if (model.bitrate != 0 && (model.bitrate < 10'000 || model.bitrate > 1'000'000))
    return false;
  if (model.tx_queue_frames < 1 || model.tx_queue_frames > kMaxTxQueueFrames)
    return false;
  if (!(model.drop_probability >= 0.0 && model.drop_probability <= 1.0))
    return false;
  if (!(model.corrupt_probability >= 0.0 && model.corrupt_probability <= 1.0))
    return false;
  SharedBus& bus = *state_->bus;
  int locked = pthread_mutex_lock(&bus.write_lock);
  if (locked == EOWNERDEAD) {
    pthread_mutex_consistent(&bus.write_lock);
    locked = 0;
  }
  if (locked != 0)
    return false;
  store(bus.bitrate, model.bitrate);
  store(bus.tx_queue_frames, model.tx_queue_frames);
  store(bus.drop_threshold, probability_threshold(model.drop_probability));
  store(bus.corrupt_threshold, probability_threshold(model.corrupt_probability));
  store(bus.seed, model.seed);
  bus.rng_state = model.seed;
  bus.wire_free_at = 0;
  store(bus.busy_ns, std::uint64_t{0});
  store(bus.model_since, monotonic_ns());
  pthread_mutex_unlock(&bus.write_lock);
  return true;
}

SimBusModel SimCanPort::bus_model() const noexcept {
  const SharedBus& bus = *state_->bus;
  SimBusModel model;
  model.bitrate = load(bus.bitrate);
  model.tx_queue_frames = load(bus.tx_queue_frames);
  model.drop_probability = threshold_probability(load(bus.drop_threshold));
  model.corrupt_probability = threshold_probability(load(bus.corrupt_threshold));
  model.seed = load(bus.seed);
  return model;
}

std::size_t SimCanPort::inject_bus_off(std::int64_t duration_ns, std::string_view label) noexcept {
  State& s = *state_;
  std::size_t hit = 0;
  // Saturating: a huge duration means "until further notice", not a wrap.
  const std::int64_t now = monotonic_ns();
  const std::int64_t duration = std::clamp<std::int64_t>(duration_ns, 0, INT64_MAX - now);
  const std::int64_t until = now + duration;
  for (std::size_t other = 0; other < kSimBusNodes; ++other) {
    SharedNode& peer = s.bus->nodes[other];
    // A node's own OFD lock never shows to itself: its own slot is alive.
    if (load(peer.in_use) == 0U || (other != s.slot && !node_slot_alive(s.bus_fd, other)))
      continue;
    if (label.empty()) {
      if (other == s.slot)
        continue;
    } else {
      const std::string_view peer_label(peer.label, strnlen(peer.label, sizeof peer.label));
      if (peer_label != label)
        continue;
    }
    store(peer.bus_off_until, until);
    fetch_add(peer.bus_off_serial, std::uint64_t{1});
    // Wake it even if it is not armed: it has news that is not a frame.
    store(peer.armed, 1U, std::memory_order_seq_cst);
    s.wake(other);
    ++hit;
  }
  return hit;
}

SimBusStatistics SimCanPort::bus_statistics() const noexcept {
  const State& s = *state_;
  const SharedBus& bus = *s.bus;
  SimBusStatistics statistics;
  statistics.frames_delivered = load(bus.delivered);
  statistics.frames_dropped = load(bus.dropped);
  statistics.frames_corrupted = load(bus.corrupted);
  statistics.frames_refused_busy = load(bus.refused_busy);
  statistics.frames_refused_bus_off = load(bus.refused_bus_off);
  statistics.busy_ns = load(bus.busy_ns);
  statistics.model_since_ns = load(bus.model_since);
  for (std::size_t slot = 0; slot < kSimBusNodes; ++slot) {
    // Live: the slot's joined lock is held (by a process that is alive:
    // its node has its cursor and receives from here on) and in use.
    if (slot == s.slot || (load(bus.nodes[slot].in_use) != 0U && node_slot_alive(s.bus_fd, slot))) {
      ++statistics.live_nodes;
    }
  }
  return statistics;
}

}  // namespace swarm::drivers
