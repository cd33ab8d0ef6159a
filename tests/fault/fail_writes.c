// LD_PRELOAD shim for the disk-full tests (disk_full_test.cpp): makes one write-type call on
// files under a folder fail with ENOSPC, as a disk that fills at that moment would.
//
//   SEL_FAULT_DIR  absolute folder; only files opened under it (and the folder itself, for the
//                  fsync of its entries) are watched, so the scene and the libraries read as usual
//   SEL_FAULT_AT   the 1-based number of the watched call that fails; unset or 0 counts only
//   SEL_FAULT_LOG  file that gets a line per watched call: "<n> <call> <path>[ FAILED]"
//
// Watched calls: write, pwrite, writev, fwrite, fflush, fsync, fdatasync on a watched descriptor
// or stream, and close/fclose of one opened for writing. Streams are watched too because
// OpenImageIO writes through stdio, whose final flush inside fclose() is the write the issue saw
// lost. A failing call loses data as a full disk would: write and fwrite write nothing, fflush
// and fclose drop the buffered bytes, and fsync, close and fclose also cut the file to half its
// size (the write-back that never reached the disk). Only the N-th call fails: the calls after
// it succeed, as they do once --force has freed the old file's space.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdio_ext.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#define MAX_FDS 4096

static pthread_mutex_t g_mutex = PTHREAD_MUTEX_INITIALIZER;
static pthread_once_t g_once = PTHREAD_ONCE_INIT;
static char g_dir[PATH_MAX];
static size_t g_dir_len;
static long g_fail_at;
static long g_count;
static int g_log = -1;
static char* g_paths[MAX_FDS];  // watched descriptors: their path; NULL when not watched
static int g_writable[MAX_FDS];

static int (*real_open)(const char*, int, ...);
static int (*real_openat)(int, const char*, int, ...);
static FILE* (*real_fopen)(const char*, const char*);
static ssize_t (*real_write)(int, const void*, size_t);
static ssize_t (*real_pwrite)(int, const void*, size_t, off_t);
static ssize_t (*real_writev)(int, const struct iovec*, int);
static size_t (*real_fwrite)(const void*, size_t, size_t, FILE*);
static int (*real_fflush)(FILE*);
static int (*real_fclose)(FILE*);
static int (*real_fsync)(int);
static int (*real_fdatasync)(int);
static int (*real_close)(int);

static void init(void) {
  real_open = dlsym(RTLD_NEXT, "open");
  real_openat = dlsym(RTLD_NEXT, "openat");
  real_fopen = dlsym(RTLD_NEXT, "fopen");
  real_write = dlsym(RTLD_NEXT, "write");
  real_pwrite = dlsym(RTLD_NEXT, "pwrite");
  real_writev = dlsym(RTLD_NEXT, "writev");
  real_fwrite = dlsym(RTLD_NEXT, "fwrite");
  real_fflush = dlsym(RTLD_NEXT, "fflush");
  real_fclose = dlsym(RTLD_NEXT, "fclose");
  real_fsync = dlsym(RTLD_NEXT, "fsync");
  real_fdatasync = dlsym(RTLD_NEXT, "fdatasync");
  real_close = dlsym(RTLD_NEXT, "close");
  const char* dir = getenv("SEL_FAULT_DIR");
  if (dir && dir[0] == '/' && strlen(dir) < sizeof(g_dir)) {
    strcpy(g_dir, dir);
    g_dir_len = strlen(g_dir);
    while (g_dir_len > 1 && g_dir[g_dir_len - 1] == '/') g_dir[--g_dir_len] = '\0';
  }
  const char* at = getenv("SEL_FAULT_AT");
  g_fail_at = at ? atol(at) : 0;
  const char* log = getenv("SEL_FAULT_LOG");
  if (log) g_log = real_open(log, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
}

static void ensure_init(void) { pthread_once(&g_once, init); }

// The absolute form of `path` as given to openat(dirfd, ...); 0 when it cannot be told.
static int absolute(int dirfd, const char* path, char* out, size_t size) {
  char base[PATH_MAX];
  if (path[0] == '/') {
    base[0] = '\0';
  } else if (dirfd == AT_FDCWD) {
    if (!getcwd(base, sizeof(base))) return 0;
  } else {
    char link[64];
    snprintf(link, sizeof(link), "/proc/self/fd/%d", dirfd);
    const ssize_t n = readlink(link, base, sizeof(base) - 1);
    if (n < 0) return 0;
    base[n] = '\0';
  }
  return snprintf(out, size, "%s%s%s", base, base[0] ? "/" : "", path) < (int)size;
}

static int under_dir(const char* p) {
  return g_dir_len > 0 && strncmp(p, g_dir, g_dir_len) == 0 &&
         (p[g_dir_len] == '\0' || p[g_dir_len] == '/');
}

static void watch(int fd, int dirfd, const char* path, int writable) {
  char abs[PATH_MAX];
  if (fd < 0 || fd >= MAX_FDS || !path || !absolute(dirfd, path, abs, sizeof(abs)) ||
      !under_dir(abs))
    return;
  pthread_mutex_lock(&g_mutex);
  free(g_paths[fd]);
  g_paths[fd] = strdup(abs);
  g_writable[fd] = writable;
  pthread_mutex_unlock(&g_mutex);
}

static void unwatch(int fd) {
  if (fd < 0 || fd >= MAX_FDS) return;
  pthread_mutex_lock(&g_mutex);
  free(g_paths[fd]);
  g_paths[fd] = NULL;
  pthread_mutex_unlock(&g_mutex);
}

// Counts a call on `fd` if it is watched (and, when `writes_only`, open for writing); returns 1
// when this call is the one to fail. Logs the call either way.
static int count_call(int fd, const char* call, int writes_only) {
  ensure_init();
  if (fd < 0 || fd >= MAX_FDS) return 0;
  pthread_mutex_lock(&g_mutex);
  int fail = 0;
  if (g_paths[fd] && (!writes_only || g_writable[fd])) {
    const long n = ++g_count;
    fail = n == g_fail_at;
    if (g_log >= 0) {
      char line[PATH_MAX + 64];
      const int len = snprintf(line, sizeof(line), "%ld %s %s%s\n", n, call, g_paths[fd],
                               fail ? " FAILED" : "");
      if (len > 0) real_write(g_log, line, (size_t)len < sizeof(line) ? (size_t)len : sizeof(line));
    }
  }
  pthread_mutex_unlock(&g_mutex);
  return fail;
}

static void cut_to_half(int fd) {
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) (void)ftruncate(fd, st.st_size / 2);
}

static int writable_flags(int flags) { return (flags & O_ACCMODE) != O_RDONLY; }

int open(const char* path, int flags, ...) {
  ensure_init();
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  const int fd = real_open(path, flags, mode);
  watch(fd, AT_FDCWD, path, writable_flags(flags));
  return fd;
}
int open64(const char* path, int flags, ...) __attribute__((alias("open")));

int openat(int dirfd, const char* path, int flags, ...) {
  ensure_init();
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  const int fd = real_openat(dirfd, path, flags, mode);
  watch(fd, dirfd, path, writable_flags(flags));
  return fd;
}
int openat64(int dirfd, const char* path, int flags, ...) __attribute__((alias("openat")));

// _FORTIFY_SOURCE builds call these instead of open/openat.
int __open_2(const char* path, int flags) { return open(path, flags); }
int __open64_2(const char* path, int flags) { return open(path, flags); }
int __openat_2(int dirfd, const char* path, int flags) { return openat(dirfd, path, flags); }
int __openat64_2(int dirfd, const char* path, int flags) { return openat(dirfd, path, flags); }

int creat(const char* path, mode_t mode) { return open(path, O_WRONLY | O_CREAT | O_TRUNC, mode); }
int creat64(const char* path, mode_t mode) __attribute__((alias("creat")));

FILE* fopen(const char* path, const char* mode) {
  ensure_init();
  FILE* f = real_fopen(path, mode);
  if (f) watch(fileno(f), AT_FDCWD, path, strpbrk(mode, "wa+") != NULL);
  return f;
}
FILE* fopen64(const char* path, const char* mode) __attribute__((alias("fopen")));

ssize_t write(int fd, const void* buf, size_t n) {
  if (count_call(fd, "write", 0)) {
    errno = ENOSPC;
    return -1;
  }
  return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void* buf, size_t n, off_t offset) {
  if (count_call(fd, "pwrite", 0)) {
    errno = ENOSPC;
    return -1;
  }
  return real_pwrite(fd, buf, n, offset);
}
ssize_t pwrite64(int fd, const void* buf, size_t n, off_t offset) __attribute__((alias("pwrite")));

ssize_t writev(int fd, const struct iovec* iov, int count) {
  if (count_call(fd, "writev", 0)) {
    errno = ENOSPC;
    return -1;
  }
  return real_writev(fd, iov, count);
}

size_t fwrite(const void* buf, size_t size, size_t n, FILE* f) {
  if (count_call(fileno(f), "fwrite", 0)) {
    errno = ENOSPC;
    return 0;
  }
  return real_fwrite(buf, size, n, f);
}

int fflush(FILE* f) {
  ensure_init();
  if (f && count_call(fileno(f), "fflush", 0)) {
    __fpurge(f);
    errno = ENOSPC;
    return EOF;
  }
  return real_fflush(f);
}

int fclose(FILE* f) {
  const int fd = fileno(f);
  const int fail = count_call(fd, "fclose", 1);
  unwatch(fd);  // glibc closes the descriptor inside fclose, without calling close()
  if (!fail) return real_fclose(f);
  __fpurge(f);
  cut_to_half(fd);
  real_fclose(f);
  errno = ENOSPC;
  return EOF;
}

int fsync(int fd) {
  if (count_call(fd, "fsync", 0)) {
    cut_to_half(fd);
    errno = ENOSPC;
    return -1;
  }
  return real_fsync(fd);
}

int fdatasync(int fd) {
  if (count_call(fd, "fdatasync", 0)) {
    cut_to_half(fd);
    errno = ENOSPC;
    return -1;
  }
  return real_fdatasync(fd);
}

int close(int fd) {
  const int fail = count_call(fd, "close", 1);
  unwatch(fd);
  if (!fail) return real_close(fd);
  cut_to_half(fd);
  real_close(fd);
  errno = ENOSPC;
  return -1;
}
