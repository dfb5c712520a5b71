#include "csdp_runner.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <tuple>

extern "C" {
#include <csdp/declarations.h>
}

#include "jointnet/designer/errors.hpp"
#include "jointnet/text.hpp"

namespace jointnet::designer::detail {
namespace {

struct ResultHeader {
  int code;
  int k;
  double pobj;
  double dobj;
  double child_ms;
};

/// A private temporary folder, removed on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "jointnet-csdp-XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (mkdtemp(buf.data()) == nullptr) {
      throw SolverError(
          std::string("CSDP: cannot create a temporary folder: ") + std::strerror(errno), -1);
    }
    path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Merged, sorted entries of one variable, grouped by block.
using BlockEntries = std::map<int, std::map<std::pair<int, int>, double>>;

BlockEntries merge(const std::vector<SdpEntry>& entries, const std::vector<int>& sizes,
                   const char* what) {
  BlockEntries out;
  for (const SdpEntry& e : entries) {
    if (e.block < 0 || e.block >= static_cast<int>(sizes.size()) || e.i < 0 || e.j < e.i ||
        e.j >= sizes[static_cast<std::size_t>(e.block)] || !std::isfinite(e.v)) {
      std::ostringstream os;
      os << "SDP problem: bad entry in " << what << " (block " << e.block << ", " << e.i << ", "
         << e.j << ", value " << e.v << ")";
      throw ConfigError(os.str());
    }
    out[e.block][{e.i, e.j}] += e.v;
  }
  for (auto& [b, m] : out) {
    for (auto it = m.begin(); it != m.end();)
      it = (it->second == 0.0) ? m.erase(it) : std::next(it);
  }
  for (auto it = out.begin(); it != out.end();)
    it = it->second.empty() ? out.erase(it) : std::next(it);
  return out;
}

template <typename T>
T* alloc(std::size_t count) {
  void* p = std::calloc(count, sizeof(T));
  if (p == nullptr) {
    std::fprintf(stdout, "jointnet: storage allocation failed\n");
    std::fflush(stdout);
    _exit(205);
  }
  return static_cast<T*>(p);
}

bool write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t w = ::write(fd, p, size);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    size -= static_cast<std::size_t>(w);
  }
  return true;
}

// CSDP's dense products are small (the 4-joint arm's largest block is 40 x 40): a BLAS thread
// pool only costs. Where libblas.so.3 is Debian's libopenblas0-pthread (apt's choice when both
// OpenBLAS variants are installed, as in a fresh Debian 12 image with python3-numpy), a 1.2 s
// delay-aware design took 350 s on 2 busy cores. OpenBLAS is asked for one thread through its
// own entry point when it is the BLAS loaded (looked up, not linked: any BLAS works).
void single_threaded_blas() {
  using SetThreads = void (*)(int);
  if (void* f = ::dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) {
    reinterpret_cast<SetThreads>(f)(1);
  }
}

// Runs in the child: builds CSDP's structures, solves, writes the result to fd, _exit()s.
[[noreturn]] void child_main(const std::vector<int>& sizes, const BlockEntries& c_entries,
                             const std::vector<BlockEntries>& vars, const Eigen::VectorXd& cost,
                             int result_fd) {
  single_threaded_blas();
  const auto t0 = std::chrono::steady_clock::now();
  const int nblocks = static_cast<int>(sizes.size());
  const int k = static_cast<int>(vars.size());
  int n = 0;
  for (int s : sizes) n += s;

  // C = -F0: full symmetric MATRIX blocks, Fortran order, 1-based blocks.
  struct blockmatrix C;
  C.nblocks = nblocks;
  C.blocks = alloc<struct blockrec>(static_cast<std::size_t>(nblocks) + 1);
  for (int b = 1; b <= nblocks; ++b) {
    const int sz = sizes[static_cast<std::size_t>(b - 1)];
    C.blocks[b].blockcategory = MATRIX;
    C.blocks[b].blocksize = sz;
    C.blocks[b].data.mat = alloc<double>(static_cast<std::size_t>(sz) * sz);
  }
  for (const auto& [b, m] : c_entries) {
    const int sz = sizes[static_cast<std::size_t>(b)];
    double* mat = C.blocks[b + 1].data.mat;
    for (const auto& [ij, v] : m) {
      const int i = ij.first + 1, j = ij.second + 1;
      mat[ijtok(i, j, sz)] = -v;
      mat[ijtok(j, i, sz)] = -v;
    }
  }
  double* a = alloc<double>(static_cast<std::size_t>(k) + 1);
  for (int i = 1; i <= k; ++i) a[i] = cost(i - 1);

  struct constraintmatrix* constraints =
      alloc<struct constraintmatrix>(static_cast<std::size_t>(k) + 1);
  for (int i = 1; i <= k; ++i) {
    constraints[i].blocks = nullptr;
    const BlockEntries& be = vars[static_cast<std::size_t>(i - 1)];
    // Prepend in reverse block order so the list ends up in increasing block order.
    for (auto it = be.rbegin(); it != be.rend(); ++it) {
      const int b = it->first;
      const auto& m = it->second;
      auto* blk = alloc<struct sparseblock>(1);
      const int ne = static_cast<int>(m.size());
      blk->blocknum = b + 1;
      blk->blocksize = sizes[static_cast<std::size_t>(b)];
      blk->constraintnum = i;
      blk->next = constraints[i].blocks;
      blk->nextbyblock = nullptr;
      blk->numentries = ne;
      blk->entries = alloc<double>(static_cast<std::size_t>(ne) + 1);
      blk->iindices = alloc<int>(static_cast<std::size_t>(ne) + 1);
      blk->jindices = alloc<int>(static_cast<std::size_t>(ne) + 1);
      int e = 1;
      for (const auto& [ij, v] : m) {
        blk->iindices[e] = ij.first + 1;
        blk->jindices[e] = ij.second + 1;
        blk->entries[e] = v;
        ++e;
      }
      constraints[i].blocks = blk;
    }
  }

  struct blockmatrix X, Z;
  double* y = nullptr;
  const double build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  double pobj = 0.0, dobj = 0.0;
  initsoln(n, k, C, a, constraints, &X, &y, &Z);
  const int ret = easy_sdp(n, k, C, a, constraints, 0.0, &X, &y, &Z, &pobj, &dobj);
  std::printf("jointnet: CSDP data built in %.3f ms\n", build_ms);
  std::fflush(stdout);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ResultHeader h{ret, k, pobj, dobj, ms};
  bool ok = write_all(result_fd, &h, sizeof h);
  ok = ok && write_all(result_fd, y + 1, sizeof(double) * static_cast<std::size_t>(k));
  ::close(result_fd);
  _exit(ok ? 0 : 99);
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tail(const std::string& s, std::size_t lines) {
  std::size_t start = s.size();
  std::size_t seen = 0;
  while (start > 0) {
    const std::size_t nl = s.rfind('\n', start - 1);
    if (nl == std::string::npos) return s;
    if (nl + 1 < s.size() && ++seen > lines) return s.substr(nl + 1);
    start = nl;
  }
  return s;
}

int count_iterations(const std::string& out) {
  int last = -1;
  std::istringstream in(out);
  std::string line;
  int total = -1;
  while (std::getline(in, line)) {
    if (line.rfind("Iter:", 0) == 0) {
      last = std::atoi(line.c_str() + 5);
    } else if (line.rfind("Total Iterations:", 0) == 0) {
      total = std::atoi(line.c_str() + 17);
    }
  }
  if (total >= 0) return total;
  return last + 1;
}

/// Validates and merges everything in the parent: CSDP's input checks call exit(206), and with
/// this they cannot trigger (sorted, unique, upper-triangle, in-range, non-empty entries).
void check_problem(const SdpProblem& problem) {
  const int k = static_cast<int>(problem.F.size());
  if (k < 1) throw ConfigError("SDP problem: needs at least one decision variable");
  if (problem.c.size() != k || !problem.c.allFinite()) {
    throw ConfigError("SDP problem: the cost vector must have one finite entry per variable");
  }
  if (problem.block_sizes.empty()) throw ConfigError("SDP problem: no blocks");
  for (int s : problem.block_sizes) {
    if (s < 1) throw ConfigError("SDP problem: block sizes must be >= 1");
  }
}

/// The merged entries of every decision variable (after check_problem).
std::vector<BlockEntries> merged_variables(const SdpProblem& problem) {
  const int k = static_cast<int>(problem.F.size());
  std::vector<BlockEntries> vars;
  vars.reserve(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    vars.push_back(merge(problem.F[static_cast<std::size_t>(i)], problem.block_sizes, "F_k"));
    if (vars.back().empty()) {
      throw ConfigError("SDP problem: variable " + std::to_string(i) +
                        " appears in no constraint (CSDP rejects empty constraints)");
    }
  }
  return vars;
}

/// CSDP's param.csdp in `dir` (the child runs there).
void write_params(const std::filesystem::path& dir, const CsdpParams& params) {
  std::ofstream pf(dir / "param.csdp");
  const std::string tol = exact_number(params.tolerance);
  pf << "axtol=" << tol << "\n"
     << "atytol=" << tol << "\n"
     << "objtol=" << tol << "\n"
     << "pinftol=1.0e8\n"
     << "dinftol=1.0e8\n"
     << "maxiter=" << params.max_iterations << "\n"
     << "minstepfrac=0.90\nmaxstepfrac=0.97\nminstepp=1.0e-8\nminstepd=1.0e-8\n"
     << "usexzgap=1\ntweakgap=0\naffine=0\nprintlevel=1\nperturbobj=1\nfastmode=0\n";
  if (!pf) throw SolverError("CSDP: cannot write " + (dir / "param.csdp").string(), -1);
}

/// The forked child that runs CSDP: its pid and the read end of its result pipe.
struct Child {
  pid_t pid = -1;
  int result_fd = -1;
};

/// Forks the child: its stdout and stderr go to `out_path`, it runs in `dir`.
Child start_child(const SdpProblem& problem, const BlockEntries& c_entries,
                  const std::vector<BlockEntries>& vars, const std::filesystem::path& dir,
                  const std::filesystem::path& out_path) {
  const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (out_fd < 0) throw SolverError("CSDP: cannot create " + out_path.string(), -1);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    ::close(out_fd);
    throw SolverError(std::string("CSDP: pipe() failed: ") + std::strerror(errno), -1);
  }
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(out_fd);
    ::close(fds[0]);
    ::close(fds[1]);
    throw SolverError(std::string("CSDP: fork() failed: ") + std::strerror(errno), -1);
  }
  if (pid == 0) {
    ::close(fds[0]);
    if (::dup2(out_fd, STDOUT_FILENO) < 0 || ::dup2(out_fd, STDERR_FILENO) < 0 ||
        ::chdir(dir.c_str()) != 0) {
      _exit(98);
    }
    child_main(problem.block_sizes, c_entries, vars, problem.c, fds[1]);
  }
  ::close(out_fd);
  ::close(fds[1]);
  return {pid, fds[0]};
}

/// Reads the child's result until it closes the pipe or `deadline` passes (`timed_out`).
std::string read_result(int fd, std::chrono::steady_clock::time_point deadline, bool& timed_out) {
  std::string data;
  timed_out = false;
  char buf[1 << 16];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fd, POLLIN, 0};
    const int pr = ::poll(&pfd, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (pr < 0 && errno == EINTR) continue;
    if (pr == 0) continue;
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    data.append(buf, static_cast<std::size_t>(r));
  }
  return data;
}

/// Judges how the child ended and decodes its result into `sol`. Throws SolverError on a
/// timeout, a crash, an exit() or a short result.
void decode_result(const std::string& data, int status, bool timed_out, int k,
                   const CsdpParams& params, SdpSolution& sol) {
  const std::size_t expected = sizeof(ResultHeader) + sizeof(double) * static_cast<std::size_t>(k);
  if (timed_out) {
    std::ostringstream os;
    os << "CSDP did not finish within " << params.timeout_s
       << " s and was stopped; its last output:\n"
       << tail(sol.output, 5);
    throw SolverError(os.str(), -SIGKILL);
  }
  if (WIFSIGNALED(status)) {
    std::ostringstream os;
    os << "CSDP crashed (signal " << WTERMSIG(status) << ", " << strsignal(WTERMSIG(status))
       << "); its last output:\n"
       << tail(sol.output, 5);
    throw SolverError(os.str(), -WTERMSIG(status));
  }
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (exit_code != 0 || data.size() != expected) {
    std::ostringstream os;
    os << "CSDP exited with status " << exit_code;
    if (exit_code == 205) os << " (storage allocation failed)";
    if (exit_code == 206) os << " (invalid problem data)";
    os << " without a solution; its last output:\n" << tail(sol.output, 5);
    throw SolverError(os.str(), exit_code);
  }
  ResultHeader h{};
  std::memcpy(&h, data.data(), sizeof h);
  sol.code = h.code;
  sol.primal_objective = h.pobj;
  sol.child_ms = h.child_ms;
  sol.dual_objective = h.dobj;
  sol.y.resize(k);
  std::memcpy(sol.y.data(), data.data() + sizeof h, sizeof(double) * static_cast<std::size_t>(k));
}

}  // namespace

SdpSolution solve_sdp_csdp(const SdpProblem& problem, const CsdpParams& params) {
  check_problem(problem);
  const BlockEntries c_entries = merge(problem.F0, problem.block_sizes, "F0");
  const std::vector<BlockEntries> vars = merged_variables(problem);
  const int k = static_cast<int>(vars.size());
  TempDir dir;
  write_params(dir.path(), params);
  const std::filesystem::path out_path = dir.path() / "csdp.out";
  const auto t0 = std::chrono::steady_clock::now();
  const Child child = start_child(problem, c_entries, vars, dir.path(), out_path);
  bool timed_out = false;
  const std::string data =
      read_result(child.result_fd,
                  t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(params.timeout_s)),
                  timed_out);
  ::close(child.result_fd);
  if (timed_out) ::kill(child.pid, SIGKILL);
  int status = 0;
  while (::waitpid(child.pid, &status, 0) < 0 && errno == EINTR) {
  }
  SdpSolution sol;
  sol.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  sol.output = read_file(out_path);
  sol.iterations = count_iterations(sol.output);
  decode_result(data, status, timed_out, k, params, sol);
  return sol;
}

}  // namespace jointnet::designer::detail
