/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * pa10ctl runtime paths: one directory per user, one socket and one lock
 * file per device.
 *
 *   directory  session.runtime_dir      (when the configuration sets it)
 *              $XDG_RUNTIME_DIR/pa10/   (when XDG_RUNTIME_DIR is an absolute path)
 *              /tmp/pa10-UID/           otherwise
 *              created mode 0700; refused unless it is a directory (not a
 *              symlink) owned by the user with no group/other access
 *   socket     DIR/dev-HASH.sock        mode 0600
 *   lock       DIR/dev-HASH.lock        flock()ed by the session; "PID URI"
 * HASH is the 64-bit FNV-1a hash of the device URI string, in hex, so two
 * different device strings get two sessions.
 */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pa10ctl.h"

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 0xcbf29ce484222325u;
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        h ^= *p;
        h *= 0x100000001b3u;
    }
    return h;
}

/* mkdir 0700 if missing, then check it is a private directory of ours. */
static int private_dir(const char *dir, bool create, char *err, size_t cap)
{
    if (create && mkdir(dir, 0700) != 0 && errno != EEXIST) {
        snprintf(err, cap, "cannot create %s: %s", dir, strerror(errno));
        return -1;
    }
    struct stat st;
    if (lstat(dir, &st) != 0) {
        snprintf(err, cap, "%s: %s", dir, strerror(errno));
        return -1;
    }
    if (!S_ISDIR(st.st_mode) || st.st_uid != getuid() || (st.st_mode & 077)) {
        snprintf(err, cap,
                 "%s is not a private directory of this user (want mode 0700, owner uid %u)",
                 dir, (unsigned)getuid());
        return -1;
    }
    return 0;
}

void ctl_paths_default_dir(char *buf, size_t cap)
{
    const char *xdg = getenv("XDG_RUNTIME_DIR");
    if (xdg && xdg[0] == '/')
        snprintf(buf, cap, "%s/pa10", xdg);
    else
        snprintf(buf, cap, "/tmp/pa10-%u", (unsigned)getuid());
}

int ctl_paths_get(const char *runtime_dir, const char *uri, bool create, ctl_paths_t *p,
                  char *err, size_t cap)
{
    memset(p, 0, sizeof *p);
    const char *xdg = runtime_dir ? NULL : getenv("XDG_RUNTIME_DIR");
    int n;
    if (runtime_dir)
        n = snprintf(p->dir, sizeof p->dir, "%s", runtime_dir);
    else if (xdg && xdg[0] == '/')
        n = snprintf(p->dir, sizeof p->dir, "%s/pa10", xdg);
    else
        n = snprintf(p->dir, sizeof p->dir, "/tmp/pa10-%u", (unsigned)getuid());
    if (n < 0 || (size_t)n >= sizeof p->dir) {
        snprintf(err, cap, "runtime directory path too long");
        return -1;
    }
    snprintf(p->hash, sizeof p->hash, "%016llx", (unsigned long long)fnv1a(uri));
    n = snprintf(p->sock, sizeof p->sock, "%s/dev-%s.sock", p->dir, p->hash);
    if (n < 0 || (size_t)n >= sizeof p->sock) {
        snprintf(err, cap, "socket path %s/dev-%s.sock longer than %zu bytes", p->dir, p->hash,
                 sizeof p->sock - 1);
        return -1;
    }
    snprintf(p->lock, sizeof p->lock, "%s/dev-%s.lock", p->dir, p->hash);

    if (xdg && xdg[0] == '/' && create) {
        struct stat st;
        if (stat(xdg, &st) != 0) {
            snprintf(err, cap, "XDG_RUNTIME_DIR %s: %s", xdg, strerror(errno));
            return -1;
        }
    }
    if (!create) {
        struct stat st;
        if (lstat(p->dir, &st) != 0)
            return 0; /* nothing there yet: no session */
    }
    return private_dir(p->dir, create, err, cap);
}

int ctl_lock_device(const ctl_paths_t *p, const char *uri, char *err, size_t cap)
{
    int fd = open(p->lock, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fd < 0) {
        snprintf(err, cap, "%s: %s", p->lock, strerror(errno));
        return -1;
    }
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        char who[64] = "";
        ssize_t r = pread(fd, who, sizeof who - 1, 0);
        long pid = r > 0 ? strtol(who, NULL, 10) : 0;
        close(fd);
        if (e == EWOULDBLOCK) {
            if (pid > 0)
                snprintf(err, cap, "device %s is in use by pa10ctl process %ld", uri, pid);
            else
                snprintf(err, cap, "device %s is in use by another pa10ctl process", uri);
            return -2;
        }
        snprintf(err, cap, "%s: %s", p->lock, strerror(e));
        return -1;
    }
    char line[300];
    int n = snprintf(line, sizeof line, "%ld %s\n", (long)getpid(), uri);
    if (n < 0 || (size_t)n >= sizeof line)
        n = (int)sizeof line - 1;
    if (ftruncate(fd, 0) != 0 || pwrite(fd, line, (size_t)n, 0) != n) {
        /* informational only: the lock itself is held */
    }
    return fd;
}
