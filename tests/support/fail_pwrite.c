/* A fault injector for the CLI tests (LD_PRELOAD): fails one chosen write (ENOSPC, as a full
 * disk would), read or fsync (EIO, as a failing device would) on a file whose path contains a
 * given text, and lets every other call through. HDF5's POSIX driver writes through pwrite,
 * hopstab's own I/O through pwrite, write and (std::ofstream) writev, so a test can fail each
 * call of a run in turn and check that every failure is reported and that nothing wrong is
 * ever installed (tests/cli/test_write_faults.py).
 *
 *   HOPSTAB_FAULT_PATH  the text the file's path must contain (e.g. ".h5.tmp")
 *   HOPSTAB_FAULT_NTH   fail the n-th such write (1-based); 0: fail none
 *   HOPSTAB_FAULT_LOG   append one line per such write ("n size offset path") to this file
 *   HOPSTAB_FAULT_STICKY  1: once that write has failed, so does every later write to any
 *                       regular file (the disk stays full); else only that one (space freed)
 *   HOPSTAB_FAULT_READS  1: count and fail reads (pread, read) instead, with EIO (a bad
 *                       sector), the modes above aside
 *   HOPSTAB_FAULT_SYNCS  1: count and fail fsync / fdatasync instead (files and folders),
 *                       with EIO
 *   HOPSTAB_FAULT_THEN_PATH  once that write has failed, so does every later write to a file
 *                       whose path contains this text (e.g. ".journal": the file being
 *                       written finds space again, the journal does not)
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

typedef ssize_t (*pwrite_fn)(int, const void*, size_t, off_t);

static pthread_mutex_t g_mu = PTHREAD_MUTEX_INITIALIZER;
static long g_seen = 0;
static int g_full = 0;    /* the sticky fault has happened */
static int g_faulted = 0; /* the chosen write has failed */

static int Sticky(void) {
  const char* s = getenv("HOPSTAB_FAULT_STICKY");
  return s && strcmp(s, "1") == 0;
}

static int Flag(const char* name) {
  const char* s = getenv(name);
  return s && strcmp(s, "1") == 0;
}
static int Reads(void) { return Flag("HOPSTAB_FAULT_READS"); }
static int Syncs(void) { return Flag("HOPSTAB_FAULT_SYNCS"); }
/* Only one kind of call is counted and failed at a time. */
static int Writes(void) { return !Reads() && !Syncs(); }

static int RegularFile(int fd) {
  struct stat st;
  return fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
}

/* The path of `fd` into `path` (false if unknown): read from /proc, a syscall per write (this
 * is a test tool). */
static int PathOf(int fd, char* path, size_t size) {
  char link[64];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t len = readlink(link, path, size - 1);
  if (len <= 0) return 0;
  path[len] = '\0';
  return 1;
}

/* Whether this write is to fail; logs each write to a HOPSTAB_FAULT_PATH file. */
static int Fault(int fd, size_t n, off_t off) {
  pthread_mutex_lock(&g_mu);
  const int full = g_full, faulted = g_faulted;
  pthread_mutex_unlock(&g_mu);
  if (full && RegularFile(fd)) return 1;
  char path[4096];
  if (!PathOf(fd, path, sizeof path)) return 0;
  const char* then = getenv("HOPSTAB_FAULT_THEN_PATH");
  if (faulted && then && *then && strstr(path, then)) return 1;
  const char* want = getenv("HOPSTAB_FAULT_PATH");
  if (!want || !*want || !strstr(path, want)) return 0;
  const char* nth_text = getenv("HOPSTAB_FAULT_NTH");
  const long nth = nth_text ? atol(nth_text) : 0;
  pthread_mutex_lock(&g_mu);
  const long k = ++g_seen;
  const char* log = getenv("HOPSTAB_FAULT_LOG");
  if (log && *log) {
    const int lfd = open(log, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (lfd >= 0) {
      char line[4200];
      const int m = snprintf(line, sizeof line, "%ld %zu %lld %s\n", k, n, (long long)off, path);
      /* the real write: this file's own takes g_mu */
      if (m > 0) (void)!syscall(SYS_write, lfd, line, (size_t)m);
      close(lfd);
    }
  }
  if (k == nth) {
    g_faulted = 1;
    if (Sticky()) g_full = 1;
  }
  pthread_mutex_unlock(&g_mu);
  return k == nth;
}

static ssize_t Call(const char* name, int fd, const void* buf, size_t n, off_t off) {
  pwrite_fn real = (pwrite_fn)dlsym(RTLD_NEXT, name);
  if (Writes() && Fault(fd, n, off)) {
    errno = ENOSPC;
    return -1;
  }
  return real(fd, buf, n, off);
}

typedef ssize_t (*write_fn)(int, const void*, size_t);

ssize_t write(int fd, const void* buf, size_t n) {
  write_fn real = (write_fn)dlsym(RTLD_NEXT, "write");
  if (Writes() && RegularFile(fd) && Fault(fd, n, lseek(fd, 0, SEEK_CUR))) {
    errno = ENOSPC;
    return -1;
  }
  return real(fd, buf, n);
}

typedef ssize_t (*writev_fn)(int, const struct iovec*, int);

ssize_t writev(int fd, const struct iovec* iov, int count) {
  writev_fn real = (writev_fn)dlsym(RTLD_NEXT, "writev");
  size_t n = 0;
  for (int i = 0; i < count; ++i) n += iov[i].iov_len;
  if (Writes() && RegularFile(fd) && Fault(fd, n, lseek(fd, 0, SEEK_CUR))) {
    errno = ENOSPC;
    return -1;
  }
  return real(fd, iov, count);
}

typedef ssize_t (*pread_fn)(int, void*, size_t, off_t);
typedef ssize_t (*read_fn)(int, void*, size_t);

static ssize_t CallRead(const char* name, int fd, void* buf, size_t n, off_t off) {
  pread_fn real = (pread_fn)dlsym(RTLD_NEXT, name);
  if (Reads() && RegularFile(fd) && Fault(fd, n, off)) {
    errno = EIO;
    return -1;
  }
  return real(fd, buf, n, off);
}

ssize_t pread(int fd, void* buf, size_t n, off_t off) { return CallRead("pread", fd, buf, n, off); }
ssize_t pread64(int fd, void* buf, size_t n, off_t off) {
  return CallRead("pread64", fd, buf, n, off);
}
ssize_t read(int fd, void* buf, size_t n) {
  read_fn real = (read_fn)dlsym(RTLD_NEXT, "read");
  if (Reads() && RegularFile(fd) && Fault(fd, n, lseek(fd, 0, SEEK_CUR))) {
    errno = EIO;
    return -1;
  }
  return real(fd, buf, n);
}

typedef int (*sync_fn)(int);

static int CallSync(const char* name, int fd) {
  sync_fn real = (sync_fn)dlsym(RTLD_NEXT, name);
  if (Syncs() && Fault(fd, 0, 0)) {
    errno = EIO;
    return -1;
  }
  return real(fd);
}

int fsync(int fd) { return CallSync("fsync", fd); }
int fdatasync(int fd) { return CallSync("fdatasync", fd); }

ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  return Call("pwrite", fd, buf, n, off);
}
ssize_t pwrite64(int fd, const void* buf, size_t n, off_t off) {
  return Call("pwrite64", fd, buf, n, off);
}
