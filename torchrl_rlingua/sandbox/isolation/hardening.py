"""The worker's OS layers, applied with the kernel's own mechanisms (ctypes over libc and libseccomp).

Standard library only (it is also run, by path, as part of the bootstrap before numpy is imported).
Each ``apply_*`` function returns a short text saying what it did, or raises :class:`LayerError`
saying why the layer could not be applied; :func:`lockdown` applies them in the order the kernel
requires and returns ``{layer: {"applied": bool, "detail": str}}``. Nothing here decides whether a
missing layer is acceptable: the host (``client.py``) checks the report against what it requires
and verifies the important layers itself from ``/proc/<pid>/``.

Order (each step needs the privileges the next ones remove):

1. ``namespaces`` (done by the bootstrap before it forks): new mount, PID, network, IPC, UTS and
   cgroup namespaces; a new user namespace as well when not started as root;
2. ``fs_view``: mounts made private, the root replaced by an empty read-only tmpfs (``pivot_root``),
   the old root detached: no file, no ``/proc``, no ``/dev`` left to open;
3. ``uid_drop`` and ``caps``: supplementary groups cleared, gid/uid set to an unprivileged id (when
   root), every capability removed from the bounding, permitted, effective, inheritable and ambient
   sets, securebits locked;
4. ``no_new_privs`` and ``dumpable`` off;
5. ``landlock``: a ruleset handling every filesystem right (and TCP bind/connect, abstract unix
   sockets and signals on newer ABIs) with no rule: nothing is allowed;
6. ``rlimits``: address space, CPU, no file size, no new descriptors, no processes, no core dumps;
7. ``seccomp``: an allow-list filter; everything else fails with EPERM, other architectures kill.
"""
from __future__ import annotations

import ctypes
import errno
import os
import platform
import resource
import signal

__all__ = ["LayerError", "LAYERS", "lockdown", "apply_pdeathsig", "unshare_namespaces", "seccomp_syscalls"]

#: every layer the worker can report, in the order of the report
LAYERS = ("empty_env", "namespaces", "netns", "fs_view", "uid_drop", "caps", "no_new_privs", "landlock",
          "rlimits", "seccomp", "pdeathsig")


class LayerError(OSError):
    """A layer could not be applied (the message says why)."""


_libc = ctypes.CDLL(None, use_errno=True)


def _check(ret, what: str):
    if ret == -1 or (isinstance(ret, int) and ret < 0 and what.startswith("syscall")):
        e = ctypes.get_errno()
        raise LayerError(e, f"{what}: {os.strerror(e)}")
    return ret


# --- constants (include/uapi/linux/*.h) ---------------------------------------------------------
CLONE_NEWNS, CLONE_NEWCGROUP, CLONE_NEWUTS, CLONE_NEWIPC = 0x00020000, 0x02000000, 0x04000000, 0x08000000
CLONE_NEWUSER, CLONE_NEWPID, CLONE_NEWNET = 0x10000000, 0x20000000, 0x40000000
PR_SET_PDEATHSIG, PR_GET_PDEATHSIG, PR_SET_DUMPABLE, PR_GET_DUMPABLE = 1, 2, 4, 3
PR_CAPBSET_READ, PR_CAPBSET_DROP, PR_SET_SECUREBITS, PR_GET_SECUREBITS = 23, 24, 28, 27
PR_SET_NO_NEW_PRIVS, PR_GET_NO_NEW_PRIVS, PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL = 38, 39, 47, 4
MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC, MS_REMOUNT, MS_BIND, MS_REC, MS_PRIVATE = 1, 2, 4, 8, 32, 4096, 16384, 1 << 18
MNT_DETACH = 2
# securebits: NOROOT, NO_SETUID_FIXUP, KEEP_CAPS, NO_CAP_AMBIENT_RAISE, each with its lock bit
SECBITS_LOCKED_ALL = 0x01 | 0x02 | 0x04 | 0x08 | 0x20 | 0x40 | 0x80
_ARCH = platform.machine()
_SYS = {  # syscalls glibc may lack a wrapper for
    "x86_64": {"pivot_root": 155, "landlock_create_ruleset": 444, "landlock_add_rule": 445, "landlock_restrict_self": 446},
    "aarch64": {"pivot_root": 41, "landlock_create_ruleset": 444, "landlock_add_rule": 445, "landlock_restrict_self": 446},
}.get(_ARCH, {})

#: the unprivileged uid/gid the worker drops to when started as root ("nobody" on Debian)
DEFAULT_UID = DEFAULT_GID = 65534


def _prctl(option, arg2=0, arg3=0, arg4=0, arg5=0) -> int:
    f = _libc.prctl
    f.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    f.restype = ctypes.c_int
    return _check(f(option, arg2, arg3, arg4, arg5), f"prctl({option})")


def _syscall(name: str, *args) -> int:
    nr = _SYS.get(name)
    if nr is None:
        raise LayerError(errno.ENOSYS, f"{name}: unknown syscall number on {_ARCH}")
    f = _libc.syscall
    f.restype = ctypes.c_long
    ret = f(ctypes.c_long(nr), *args)
    if ret < 0:
        e = ctypes.get_errno()
        raise LayerError(e, f"{name}: {os.strerror(e)}")
    return ret


# --- pdeathsig ----------------------------------------------------------------------------------
def apply_pdeathsig(expected_parent: int | None = None) -> str:
    """SIGKILL this process when its parent dies (and exit now if that already happened)."""
    _prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if expected_parent is not None and os.getppid() != expected_parent:
        os._exit(70)
    sig = ctypes.c_int(0)
    f = _libc.prctl
    f.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    f(PR_GET_PDEATHSIG, ctypes.byref(sig), 0, 0, 0)
    f.argtypes = None
    if sig.value != signal.SIGKILL:
        raise LayerError(0, "PR_SET_PDEATHSIG did not stick")
    return "SIGKILL on parent death"


# --- namespaces ---------------------------------------------------------------------------------
def unshare_namespaces(as_root: bool) -> tuple[int, str]:
    """Enter new mount, PID (for children), network, IPC, UTS and cgroup namespaces, and a new user
    namespace when not root. Returns ``(flags applied, detail)``; raises when none could be made."""
    base = CLONE_NEWNS | CLONE_NEWPID | CLONE_NEWNET | CLONE_NEWIPC | CLONE_NEWUTS
    flags = base | (0 if as_root else CLONE_NEWUSER)
    uid, gid = os.getuid(), os.getgid()
    _check(_libc.unshare(ctypes.c_int(flags)), "unshare(mount|pid|net|ipc|uts" + ("" if as_root else "|user") + ")")
    if not as_root:
        with open("/proc/self/setgroups", "w") as f:
            f.write("deny")
        with open("/proc/self/uid_map", "w") as f:
            f.write(f"0 {uid} 1")
        with open("/proc/self/gid_map", "w") as f:
            f.write(f"0 {gid} 1")
    extra = ""
    if _libc.unshare(ctypes.c_int(CLONE_NEWCGROUP)) == 0:
        flags |= CLONE_NEWCGROUP
        extra = ", cgroup"
    names = "mount, pid, net, ipc, uts" + extra + ("" if as_root else ", user (uid 0 inside = %d outside)" % uid)
    return flags, names


# --- filesystem view ----------------------------------------------------------------------------
def _mount_ns_is_private(host_mnt_ns: str | None) -> bool:
    try:
        return host_mnt_ns is not None and os.readlink("/proc/self/ns/mnt") != host_mnt_ns
    except OSError:
        return False


def apply_fs_view(host_mnt_ns: str | None = None) -> str:
    """Replace the root by an empty, read-only tmpfs in this (private) mount namespace. Refuses unless
    this process is in a mount namespace other than the host's (``host_mnt_ns``, the link text of the
    host's ``/proc/self/ns/mnt``): it must never touch the host's mounts."""
    if not _mount_ns_is_private(host_mnt_ns):
        raise LayerError(0, "not in a private mount namespace; refusing to change mounts")
    mount, umount2 = _libc.mount, _libc.umount2
    mount.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_ulong, ctypes.c_char_p]
    # never propagate anything back to the host's mount namespace
    _check(mount(None, b"/", None, MS_REC | MS_PRIVATE, None), "mount(/, MS_REC|MS_PRIVATE)")
    base = next((d for d in ("/tmp", "/mnt", "/proc") if os.path.isdir(d)), None)
    if base is None:
        raise LayerError(errno.ENOENT, "no directory to mount the empty root on")
    bb = base.encode()
    _check(mount(b"none", bb, b"tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC, b"size=16k,nr_inodes=8,mode=0555"),
           f"mount(tmpfs on {base})")
    os.mkdir(base + "/.old", 0o000)
    if hasattr(_libc, "pivot_root"):
        _libc.pivot_root.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
        _check(_libc.pivot_root(bb, bb + b"/.old"), "pivot_root")
    else:
        _syscall("pivot_root", ctypes.c_char_p(bb), ctypes.c_char_p(bb + b"/.old"))
    os.chdir("/")
    _check(umount2(b"/.old", MNT_DETACH), "umount2(old root)")
    os.rmdir("/.old")
    _check(mount(None, b"/", None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC, None),
           "remount / read-only")
    left = os.listdir("/")
    if left:
        raise LayerError(0, f"the new root is not empty: {left}")
    return "empty read-only tmpfs as root (no files, no /proc, no /dev)"


# --- privileges -----------------------------------------------------------------------------------
class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


_CAP_V3 = 0x20080522


def _capget() -> tuple[int, int, int]:
    hdr, data = _CapHeader(_CAP_V3, 0), (_CapData * 2)()
    _check(_libc.capget(ctypes.byref(hdr), data), "capget")
    eff = data[0].effective | (data[1].effective << 32)
    prm = data[0].permitted | (data[1].permitted << 32)
    inh = data[0].inheritable | (data[1].inheritable << 32)
    return eff, prm, inh


def _last_cap() -> int:
    try:
        with open("/proc/sys/kernel/cap_last_cap") as f:
            return int(f.read())
    except (OSError, ValueError):
        return 63


def current_caps() -> dict:
    eff, prm, inh = _capget()
    bnd = 0
    for cap in range(64):
        try:
            if _prctl(PR_CAPBSET_READ, cap) == 1:
                bnd |= 1 << cap
        except LayerError:
            break
    return {"effective": eff, "permitted": prm, "inheritable": inh, "bounding": bnd}


def apply_privilege_drop(uid: int, gid: int, last_cap: int) -> tuple[str, str]:
    """Clear groups, drop to ``uid``/``gid`` when root, remove every capability. Returns the
    ``(uid_drop, caps)`` details."""
    was_root = os.geteuid() == 0
    for cap in range(last_cap + 1):  # the bounding set (needs CAP_SETPCAP, so first)
        try:
            _prctl(PR_CAPBSET_DROP, cap)
        except LayerError as err:
            if err.errno != errno.EINVAL:
                raise
    try:
        _prctl(PR_SET_SECUREBITS, SECBITS_LOCKED_ALL)
    except LayerError:
        pass  # a kernel without the ambient bits; the caps checks below still hold
    _prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL)
    try:
        os.setgroups([])
    except PermissionError:
        if not _in_user_namespace():
            raise
        # setgroups is denied in an unprivileged user namespace (it had to be, to map the gid):
        # the groups cannot change at all there
    if was_root and not _in_user_namespace():
        os.setresgid(gid, gid, gid)
        os.setresuid(uid, uid, uid)
        uid_detail = f"uid {uid}, gid {gid}, no groups"
    else:
        uid_detail = f"not root: uid {os.getuid()} inside a user namespace (the invoking uid outside), no groups"
    hdr, data = _CapHeader(_CAP_V3, 0), (_CapData * 2)()
    _check(_libc.capset(ctypes.byref(hdr), data), "capset(0)")
    caps = current_caps()
    if any(caps.values()):
        raise LayerError(0, f"capabilities left: {caps}")
    if was_root and not _in_user_namespace():
        r, g = os.getresuid(), os.getresgid()
        if set(r) != {uid} or set(g) != {gid} or os.getgroups():
            raise LayerError(0, f"uid/gid drop did not stick: {r} {g}")
    return uid_detail, "none (bounding, permitted, effective, inheritable, ambient all empty; securebits locked)"


_USERNS = None


def _in_user_namespace() -> bool:
    return bool(_USERNS)


def apply_no_new_privs() -> str:
    _prctl(PR_SET_NO_NEW_PRIVS, 1)
    _prctl(PR_SET_DUMPABLE, 0)
    if _prctl(PR_GET_NO_NEW_PRIVS) != 1:
        raise LayerError(0, "PR_SET_NO_NEW_PRIVS did not stick")
    return "no_new_privs=1, dumpable=0"


# --- landlock -----------------------------------------------------------------------------------
class _RulesetAttr(ctypes.Structure):
    _fields_ = [("handled_access_fs", ctypes.c_uint64), ("handled_access_net", ctypes.c_uint64),
                ("scoped", ctypes.c_uint64)]


def landlock_abi() -> int:
    try:
        return _syscall("landlock_create_ruleset", None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    except LayerError:
        return 0


def apply_landlock() -> str:
    """Deny every filesystem access right (and, where the ABI has them, TCP bind/connect, abstract
    unix sockets and signals to processes outside the domain)."""
    abi = landlock_abi()
    if abi < 1:
        raise LayerError(errno.ENOSYS, "Landlock is not available (kernel < 5.13 or not enabled in the LSM list)")
    fs = (1 << 13) - 1                     # ABI 1: execute .. make_sym
    if abi >= 2:
        fs |= 1 << 13                      # refer
    if abi >= 3:
        fs |= 1 << 14                      # truncate
    if abi >= 5:
        fs |= 1 << 15                      # ioctl_dev
    net = 0b11 if abi >= 4 else 0          # bind_tcp, connect_tcp
    scoped = 0b11 if abi >= 6 else 0       # abstract_unix_socket, signal
    attr = _RulesetAttr(fs, net, scoped)
    size = 8 if abi < 4 else (16 if abi < 6 else 24)
    fd = _syscall("landlock_create_ruleset", ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0))
    try:
        _syscall("landlock_restrict_self", ctypes.c_int(fd), ctypes.c_uint32(0))
    finally:
        os.close(fd)
    parts = ["all filesystem access denied"]
    if net:
        parts.append("TCP bind/connect denied")
    if scoped:
        parts.append("signals and abstract unix sockets scoped to the worker")
    return f"ABI {abi}: " + ", ".join(parts)


# --- rlimits ------------------------------------------------------------------------------------
def address_space_now() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def apply_rlimits(memory_mb: int, cpu_s: int, vm_now: int) -> str:
    """``memory_mb`` on top of the address space in use now (``vm_now``, read before /proc went away)."""
    cap = vm_now + int(memory_mb) * 1024 * 1024
    wanted = [
        ("AS", resource.RLIMIT_AS, cap), ("CPU", resource.RLIMIT_CPU, int(cpu_s)),
        ("FSIZE", resource.RLIMIT_FSIZE, 0), ("CORE", resource.RLIMIT_CORE, 0), ("NPROC", resource.RLIMIT_NPROC, 0),
        ("MEMLOCK", resource.RLIMIT_MEMLOCK, 0), ("MSGQUEUE", resource.RLIMIT_MSGQUEUE, 0),
        ("LOCKS", getattr(resource, "RLIMIT_LOCKS", 10), 0), ("NOFILE", resource.RLIMIT_NOFILE, 0),
    ]
    done = []
    for name, res, value in wanted:
        soft, hard = resource.getrlimit(res)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(res, (value, value))
        if resource.getrlimit(res) != (value, value):
            raise LayerError(0, f"RLIMIT_{name} did not stick")
        done.append(f"{name}={value}")
    return ", ".join(done)


# --- seccomp ------------------------------------------------------------------------------------
#: allowed without argument checks: memory management, clocks, exit, signal return, randomness
_SECCOMP_ALLOW = (
    "brk mmap munmap mremap madvise mprotect futex clock_gettime clock_getres gettimeofday time "
    "exit exit_group rt_sigreturn rt_sigprocmask getrandom sched_yield getpid gettid close"
).split()


def seccomp_syscalls(read_fd: int, write_fd: int) -> dict:
    """``{name: None | (arg index, value)}``: the filter's allow-list (read/write only on the pipes)."""
    out = {name: None for name in _SECCOMP_ALLOW}
    out["read"] = (0, read_fd)
    out["write"] = (0, write_fd)
    return out


class _ArgCmp(ctypes.Structure):
    _fields_ = [("arg", ctypes.c_uint), ("op", ctypes.c_int), ("datum_a", ctypes.c_uint64), ("datum_b", ctypes.c_uint64)]


_SCMP_ACT_ALLOW, _SCMP_CMP_EQ, _SCMP_FLTATR_CTL_TSYNC = 0x7FFF0000, 4, 4


_LIBSECCOMP = None


def load_libseccomp():
    """Load libseccomp now (it must be loaded while files still exist); None when it is missing."""
    global _LIBSECCOMP
    if _LIBSECCOMP is None:
        for name in ("libseccomp.so.2", "libseccomp.so"):
            try:
                _LIBSECCOMP = ctypes.CDLL(name, use_errno=True)
                break
            except OSError:
                continue
    return _LIBSECCOMP


def apply_seccomp(read_fd: int, write_fd: int) -> str:
    lib = load_libseccomp()
    if lib is None:
        raise LayerError(errno.ENOENT, "libseccomp.so.2 not found; install libseccomp2")
    lib.seccomp_init.restype = ctypes.c_void_p
    lib.seccomp_init.argtypes = [ctypes.c_uint32]
    lib.seccomp_rule_add_array.argtypes = [ctypes.c_void_p, ctypes.c_uint32, ctypes.c_int, ctypes.c_uint,
                                           ctypes.POINTER(_ArgCmp)]
    lib.seccomp_load.argtypes = [ctypes.c_void_p]
    lib.seccomp_release.argtypes = [ctypes.c_void_p]
    lib.seccomp_attr_set.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32]
    lib.seccomp_syscall_resolve_name.argtypes = [ctypes.c_char_p]
    ctx = lib.seccomp_init(0x00050000 | errno.EPERM)  # default: fail with EPERM
    if not ctx:
        raise LayerError(0, "seccomp_init failed")
    try:
        lib.seccomp_attr_set(ctx, _SCMP_FLTATR_CTL_TSYNC, 1)
        allowed = []
        for sc, cond in seccomp_syscalls(read_fd, write_fd).items():
            nr = lib.seccomp_syscall_resolve_name(sc.encode())
            if nr < 0:
                continue  # not a syscall on this architecture (e.g. "time" on aarch64)
            if cond is None:
                rc = lib.seccomp_rule_add_array(ctx, _SCMP_ACT_ALLOW, nr, 0, None)
            else:
                arr = (_ArgCmp * 1)(_ArgCmp(cond[0], _SCMP_CMP_EQ, cond[1], 0))
                rc = lib.seccomp_rule_add_array(ctx, _SCMP_ACT_ALLOW, nr, 1, arr)
            if rc < 0:
                raise LayerError(-rc, f"seccomp_rule_add({sc}): {os.strerror(-rc)}")
            allowed.append(sc if cond is None else f"{sc}(fd {cond[1]})")
        rc = lib.seccomp_load(ctx)
        if rc < 0:
            raise LayerError(-rc, f"seccomp_load: {os.strerror(-rc)}")
    finally:
        lib.seccomp_release(ctx)
    return "allow-list, default EPERM: " + " ".join(allowed)


# --- all of it ----------------------------------------------------------------------------------
def lockdown(*, read_fd: int, write_fd: int, memory_mb: int, cpu_s: int, uid: int = DEFAULT_UID,
             gid: int = DEFAULT_GID, skip=(), in_user_namespace: bool = False, pre_report: dict | None = None,
             host_mnt_ns: str | None = None) -> dict:
    """Apply every layer not in ``skip`` (tests only); never raises: a failed layer is reported."""
    global _USERNS
    _USERNS = in_user_namespace
    report = dict(pre_report or {})

    def run(layer, fn, *args):
        if layer in skip:
            report[layer] = {"applied": False, "detail": "skipped on request (test option)"}
            return None
        try:
            out = fn(*args)
        except Exception as err:  # noqa: BLE001 - reported, the host refuses to use the worker
            report[layer] = {"applied": False, "detail": f"{type(err).__name__}: {err}"}
            return None
        return out

    last = _last_cap()  # /proc is gone after the fs step
    vm_now = address_space_now()
    load_libseccomp()
    threads = len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else 1
    if threads != 1:
        for layer in ("fs_view", "uid_drop", "caps", "no_new_privs", "landlock", "seccomp"):
            report[layer] = {"applied": False, "detail": f"the worker has {threads} threads; refusing to lock down"}
        return report
    d = run("fs_view", apply_fs_view, host_mnt_ns)
    if d:
        report["fs_view"] = {"applied": True, "detail": d}
    if "uid_drop" in skip and "caps" in skip:
        report["uid_drop"] = report["caps"] = {"applied": False, "detail": "skipped on request (test option)"}
    else:
        try:
            u, c = apply_privilege_drop(uid, gid, last)
            report["uid_drop"] = {"applied": True, "detail": u}
            report["caps"] = {"applied": True, "detail": c}
        except Exception as err:  # noqa: BLE001
            report["uid_drop"] = report["caps"] = {"applied": False, "detail": f"{type(err).__name__}: {err}"}
    for layer, fn, args in (("no_new_privs", apply_no_new_privs, ()), ("landlock", apply_landlock, ()),
                            ("rlimits", apply_rlimits, (memory_mb, cpu_s, vm_now)),
                            ("seccomp", apply_seccomp, (read_fd, write_fd))):
        d = run(layer, fn, *args)
        if d:
            report[layer] = {"applied": True, "detail": d}
    return report
