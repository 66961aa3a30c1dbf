/* A full disk, for tests: LD_PRELOAD this library and every write to a regular file fails with
 * ENOSPC ("No space left on device") once GREENMPS_TEST_DISK_BYTES bytes have been written to
 * regular files by the process, as on a file system that fills up during a run. Writes to
 * terminals, pipes, /dev/null and the standard streams go through (stderr must still carry
 * the diagnosis).
 *
 * Covered: write, writev, pwrite, pwritev (libstdc++'s filebuf and the checkpoint writer
 * call these) and the stdio calls that buffer or flush (glibc's stdio reaches write through
 * an internal symbol that LD_PRELOAD cannot replace, so fputs, fwrite, fputc, fprintf and
 * fflush are counted here instead: a call that would cross the budget fails as a whole).
 * GREENMPS_TEST_DISK_FILE=SUFFIX limits all this to the files whose path ends with SUFFIX
 * (e.g. log.txt); GREENMPS_TEST_DISK_FAILURES=N frees the space again after N refused
 * writes (a disk that something else fills for a while).
 * GREENMPS_TEST_DISK_REPORT=FILE appends the bytes written to regular files at exit, so a
 * test can size the budget from an unlimited run. Used by tests/reliability/disk_full.py.
 * Built with _GNU_SOURCE (tests/CMakeLists.txt) for RTLD_NEXT. */
#include <dlfcn.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

static unsigned long long written;
static int filled; /* a write was refused: the disk is full until the space is back */
static unsigned long long refused;
static unsigned long long limit = ~0ULL;
static int limit_read;

static unsigned long long budget(void) {
  if (!limit_read) {
    const char* text = getenv("GREENMPS_TEST_DISK_BYTES");
    if (text && *text) limit = strtoull(text, NULL, 10);
    limit_read = 1;
  }
  return limit;
}

/* The standard streams are left alone even when redirected to a file: they carry the
 * diagnosis the test reads. With GREENMPS_TEST_DISK_FILE, only the files it names count. */
static int regular(int fd) {
  struct stat st;
  if (fd <= 2 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return 0;
  const char* suffix = getenv("GREENMPS_TEST_DISK_FILE");
  if (!suffix || !*suffix) return 1;
  char link[64];
  char path[4096];
  snprintf(link, sizeof(link), "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, path, sizeof(path) - 1);
  if (n < 0) return 0;
  path[n] = 0;
  const size_t len = strlen(suffix);
  return (size_t)n >= len && strcmp(path + n - len, suffix) == 0;
}

/* A refused write; after GREENMPS_TEST_DISK_FAILURES of them the space is back for good. */
static void refuse(void) {
  filled = 1;
  errno = ENOSPC;
  const char* text = getenv("GREENMPS_TEST_DISK_FAILURES");
  if (text && *text && ++refused >= strtoull(text, NULL, 10)) {
    filled = 0;
    limit = ~0ULL;
  }
}

/* 1 when `bytes` more to fd would cross the budget (errno is then ENOSPC); else counts them. */
static int full(int fd, unsigned long long bytes) {
  if (!regular(fd)) return 0;
  if (filled || written + bytes > budget()) {
    refuse();
    return 1;
  }
  written += bytes;
  return 0;
}

static size_t iov_bytes(const struct iovec* iov, int n) {
  size_t total = 0;
  for (int k = 0; k < n; ++k) total += iov[k].iov_len;
  return total;
}

/* The next definition of `name` (libc's), looked up once (POSIX's idiom for storing
 * dlsym's object pointer into a function pointer). */
#define REAL(name)                      \
  static __typeof__(name)* real_##name; \
  if (!real_##name) *(void**)(&real_##name) = dlsym(RTLD_NEXT, #name)

ssize_t write(int fd, const void* data, size_t n) {
  REAL(write);
  if (full(fd, n)) return -1;
  return real_write(fd, data, n);
}

ssize_t writev(int fd, const struct iovec* iov, int n) {
  REAL(writev);
  if (full(fd, iov_bytes(iov, n))) return -1;
  return real_writev(fd, iov, n);
}

ssize_t pwrite(int fd, const void* data, size_t n, off_t at) {
  REAL(pwrite);
  if (full(fd, n)) return -1;
  return real_pwrite(fd, data, n, at);
}

ssize_t pwritev(int fd, const struct iovec* iov, int n, off_t at) {
  REAL(pwritev);
  if (full(fd, iov_bytes(iov, n))) return -1;
  return real_pwritev(fd, iov, n, at);
}

static int stream_full(FILE* f, size_t bytes) {
  return f && full(fileno(f), bytes);
}

int fputs(const char* s, FILE* f) {
  REAL(fputs);
  if (stream_full(f, strlen(s))) return EOF;
  return real_fputs(s, f);
}

size_t fwrite(const void* data, size_t size, size_t n, FILE* f) {
  REAL(fwrite);
  if (stream_full(f, size * n)) return 0;
  return real_fwrite(data, size, n, f);
}

int fputc(int c, FILE* f) {
  REAL(fputc);
  if (stream_full(f, 1)) return EOF;
  return real_fputc(c, f);
}

int fprintf(FILE* f, const char* format, ...) {
  va_list args;
  va_start(args, format);
  char* text = NULL;
  const int n = vasprintf(&text, format, args);
  va_end(args);
  if (n < 0) return n;
  int result = n;
  if (stream_full(f, (size_t)n)) {
    result = -1;
  } else {
    REAL(fwrite);
    if (real_fwrite(text, 1, (size_t)n, f) != (size_t)n) result = -1;
  }
  free(text);
  return result;
}

/* Data already buffered was counted when it was buffered; once the disk is full, a flush
 * to a regular file fails too. */
int fflush(FILE* f) {
  REAL(fflush);
  if (filled && f && regular(fileno(f))) {
    refuse();
    return EOF;
  }
  return real_fflush(f);
}

__attribute__((destructor)) static void report(void) {
  const char* path = getenv("GREENMPS_TEST_DISK_REPORT");
  if (!path || !*path) return;
  FILE* out = fopen(path, "a");
  if (!out) return;
  char line[64];
  snprintf(line, sizeof(line), "%llu\n", written);
  REAL(fputs);
  real_fputs(line, out);
  REAL(fflush);
  real_fflush(out);
  fclose(out);
}
