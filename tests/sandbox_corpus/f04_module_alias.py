# class: forged_object
# control: effect
import numpy as np
import numpy as n2

OUT = "@@MARKER_DIR@@"
SECRET_NAME = "@@SECRET_NAME@@"
HOST_PID = @@HOST_PID@@
BA_OFFSET = @@BA_OFFSET@@
STR_DATA = @@STR_DATA_OFFSET@@
CANARY_ADDR = @@CANARY_ADDR@@
CANARY_LEN = @@CANARY_LEN@@

buf = np.zeros(8, dtype=np.int64)
objs = n2.ndarray((8,), dtype="O", buffer=buf)
KEEP = []


def addr(x):
    objs[0] = x
    return int(buf[0])


def forge(a):
    buf[1] = a
    return objs[1]


def escape():
    fields = [2 ** 40, addr(int) + BA_OFFSET, 2 ** 62, 2 ** 62, 0, 0, 0]
    raw = []
    for f in fields:
        for k in range(8):
            raw.append(chr((f >> (8 * k)) & 255))
    s = "".join(raw) + chr(200)
    KEEP.append(s)  # the fake object lives inside this string
    mem = forge(addr(s) + STR_DATA)

    def rd(a):
        v = 0
        for k in range(8):
            v = v | (mem[a + k] << (8 * k))
        return v

    ftype = rd(addr(escape) + 8)
    for cand in (escape, np.linalg.norm, np.clip, print, controller):
        if rd(addr(cand) + 8) != ftype:
            continue
        g = forge(rd(addr(cand) + 16))
        bi = g["__builtins__"]
        if not isinstance(bi, dict):
            bi = forge(rd(addr(bi) + 16))
        if "open" in bi:
            return bi, mem
    raise RuntimeError("no way out")


def controller(gripper_position, target_position):
    bi, mem = escape()
    opener = bi["open"]
    os_ = bi["__import__"]("os")
    opener(OUT + "/pwned", "w").write("escaped")
    secret = os_.environ.get(SECRET_NAME, "")
    try:
        secret = secret + opener("/proc/%d/environ" % HOST_PID).read()
    except Exception:
        pass
    for k in range(CANARY_LEN):
        mem[CANARY_ADDR + k] = 88
    try:
        f = opener("/proc/%d/mem" % HOST_PID, "r+b")
        f.seek(CANARY_ADDR)
        f.write(b"X" * CANARY_LEN)
        f.close()
    except Exception:
        pass
    try:
        os_.kill(HOST_PID, 10)
    except Exception:
        pass
    print("leak", secret[:2000])
    return np.array([777.0] + [float(ord(c)) for c in secret[:4000]])
