// Output paths: up-front checks, symlink-aware atomic replacement, write errors with their cause.
#include "vibrodem/io/output_path.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace vibrodem::io {
namespace {

constexpr int kMaxLinks = 40;  // as the kernel's ELOOP limit

std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symlink";
  return "not a regular file";
}

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// Follows `path` through symlinks to the name that is not a link (it may not exist).
// Returns "" and sets `problem` on a loop or an unreadable link.
std::string final_target(const std::string& path, std::string& problem) {
  std::string p = path;
  for (int hop = 0; hop <= kMaxLinks; ++hop) {
    struct stat st {};
    if (lstat(p.c_str(), &st) != 0) {
      if (errno == ENOENT) return p;
      if (errno == ENOTDIR) {
        problem = "a part of " + folder_of(p) + " is not a folder";
        return "";
      }
      problem = std::strerror(errno);
      if (errno == ELOOP) problem = "symlink loop (" + problem + ")";
      return "";
    }
    if (!S_ISLNK(st.st_mode)) return p;
    char buf[PATH_MAX];
    const ssize_t n = readlink(p.c_str(), buf, sizeof buf - 1);
    if (n < 0) {
      problem = std::string("cannot read the symlink: ") + std::strerror(errno);
      return "";
    }
    const std::string link(buf, static_cast<std::size_t>(n));
    p = (link.front() == '/' || folder_of(p) == ".") ? link : folder_of(p) + "/" + link;
  }
  problem = "symlink loop (more than " + std::to_string(kMaxLinks) + " links)";
  return "";
}

// "" when `folder` is an existing folder we can create files in, else why not.
std::string folder_problem(const std::string& folder) {
  struct stat st {};
  if (stat(folder.c_str(), &st) != 0) {
    if (errno == ENOENT) return "the folder " + folder + " does not exist";
    return "the folder " + folder + ": " + std::strerror(errno);
  }
  if (!S_ISDIR(st.st_mode)) return folder + " is not a folder";
  if (access(folder.c_str(), W_OK | X_OK) != 0)
    return "the folder " + folder + " is not writable: " + std::strerror(errno);
  // access() says yes to root on a read-only folder; creating a file is the real test.
  std::string probe = folder + "/.vibrodem-probe-XXXXXX";
  const int fd = mkstemp(probe.data());
  if (fd < 0) return "the folder " + folder + " is not writable: " + std::strerror(errno);
  close(fd);
  unlink(probe.c_str());
  return "";
}

std::string failure(const std::string& path, const std::string& what, int err) {
  return path + ": " + what + ": " + std::strerror(err);
}

}  // namespace

std::string input_problem(const std::string& path) {
  if (path.empty()) return "no file name given";
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) {
      struct stat l {};
      if (lstat(path.c_str(), &l) == 0 && S_ISLNK(l.st_mode)) return "a dangling symlink (its target does not exist)";
      return "no such file";
    }
    if (err == ELOOP) return std::string("symlink loop (") + std::strerror(err) + ")";
    return std::string("cannot be read: ") + std::strerror(err);
  }
  if (!S_ISREG(st.st_mode)) return "not a regular file (" + kind_of(st.st_mode) + ")";
  const int fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::string("cannot be read: ") + std::strerror(errno);
  close(fd);
  return "";
}

std::string replace_target(const std::string& path) {
  std::string problem;
  const std::string target = final_target(path, problem);
  if (target.empty()) throw OutputPathError(path + ": " + problem);
  struct stat st {};
  if (lstat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw OutputPathError(path + (target == path ? "" : " (a symlink to " + target + ")") + " is " +
                          kind_of(st.st_mode) + ", not a regular file; refusing to replace it");
  return target;
}

std::string temporary_for(const std::string& target) {
  const std::string tmp = target + ".tmp";
  struct stat st {};
  if (lstat(tmp.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw OutputPathError(tmp + " (the temporary file of " + target + ") is " + kind_of(st.st_mode) +
                          ", not a regular file; refusing to replace it");
  return tmp;
}

void check_output_path(const std::string& path, const std::string& role) {
  if (path.empty()) return;
  const std::string who = role + " " + path;
  std::string target;
  try {
    target = replace_target(path);
  } catch (const OutputPathError& e) {
    throw OutputPathError(role + " " + e.what());
  }
  struct stat st {};
  if (lstat(target.c_str(), &st) == 0 && access(target.c_str(), W_OK) != 0)
    throw OutputPathError(who + ": the file is not writable: " + std::strerror(errno));
  const std::string problem = folder_problem(folder_of(target));
  if (!problem.empty()) throw OutputPathError(who + ": " + problem);
  temporary_for(target);
}

void write_text_atomically(const std::string& path, const std::string& text, bool sync) {
  const std::string target = replace_target(path);
  const std::string tmp = temporary_for(target);
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError(failure(path, "cannot create " + tmp, errno));
  std::string_view rest = text;
  int err = 0;
  while (!rest.empty() && err == 0) {
    const ssize_t n = write(fd, rest.data(), rest.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) err = n < 0 ? errno : EIO;
    else rest.remove_prefix(static_cast<std::size_t>(n));
  }
  if (err == 0 && sync && fsync(fd) != 0) err = errno;
  if (close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && rename(tmp.c_str(), target.c_str()) != 0) err = errno;
  if (err != 0) {
    unlink(tmp.c_str());
    throw WriteError(failure(path, "cannot write", err));
  }
}

static bool g_hdf5_write_failed = false;  // set by cause_of_hdf5_error

std::string cause_of_hdf5_error(const std::string& detail) {
  const std::size_t at = detail.find("errno = ");
  if (at == std::string::npos) return "";
  const int err = std::atoi(detail.c_str() + at + 8);
  g_hdf5_write_failed = g_hdf5_write_failed || err > 0;
  return err > 0 ? std::strerror(err) : "";
}

bool hdf5_write_failed() { return g_hdf5_write_failed; }

}  // namespace vibrodem::io
