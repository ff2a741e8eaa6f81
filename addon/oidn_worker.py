"""Runs Intel Open Image Denoise on one image, in its own process (denoise.py starts it).

Why a process of its own: OIDN (with its TBB) takes Debian's Blender 3.4 down when loaded into it
("munmap_chunk(): invalid pointer", measured; Blender there allocates with jemalloc), and a crash in a
native library must never lose an artist's work. Here, a crash only costs the denoised image.

Only the standard library (ctypes), so any Python 3 runs it, Blender's own included.
Usage: oidn_worker.py LIBRARY WIDTH HEIGHT DIR; DIR holds color.f32, albedo.f32 and normal.f32 (float32
RGB, rows in order) and receives output.f32. Exit code 0, or 1 with the reason on stderr.
"""
import ctypes
import os
import sys

DEVICE_CPU = 1  # OIDNDeviceType
FORMAT_FLOAT3 = 3  # OIDNFormat


def fail(message: str) -> None:
    sys.stderr.write(message + "\n")
    sys.exit(1)


def bind(lib):
    void_p, char_p, size_t = ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t
    signatures = {
        "oidnNewDevice": (void_p, [ctypes.c_int]),
        "oidnCommitDevice": (None, [void_p]),
        "oidnGetDeviceError": (ctypes.c_int, [void_p, ctypes.POINTER(char_p)]),
        "oidnNewFilter": (void_p, [void_p, char_p]),
        "oidnSetSharedFilterImage": (None, [void_p, char_p, void_p, ctypes.c_int, size_t, size_t, size_t, size_t,
                                            size_t]),
        "oidnSetFilterBool": (None, [void_p, char_p, ctypes.c_bool]),
        "oidnCommitFilter": (None, [void_p]),
        "oidnExecuteFilter": (None, [void_p]),
        "oidnReleaseFilter": (None, [void_p]),
        "oidnReleaseDevice": (None, [void_p]),
    }
    for name, (result, arguments) in signatures.items():
        function = getattr(lib, name)
        function.restype, function.argtypes = result, arguments
    return lib


def main(argv) -> None:
    library, width, height, folder = argv[0], int(argv[1]), int(argv[2]), argv[3]
    try:
        lib = bind(ctypes.CDLL(library))
    except (OSError, AttributeError) as error:
        fail(f"cannot load Open Image Denoise from {library}: {error}")
    size = width * height * 3 * 4
    buffers = {}
    for name in ("color", "albedo", "normal"):
        with open(os.path.join(folder, f"{name}.f32"), "rb") as f:
            data = f.read()
        if len(data) != size:
            fail(f"{name}.f32 holds {len(data)} bytes, expected {size}")
        buffers[name] = ctypes.create_string_buffer(data, size)
    buffers["output"] = ctypes.create_string_buffer(size)

    def check(device, what):
        message = ctypes.c_char_p()
        if lib.oidnGetDeviceError(device, ctypes.byref(message)) != 0:
            fail(f"Open Image Denoise failed ({what}): {(message.value or b'').decode(errors='replace')}")

    device = lib.oidnNewDevice(DEVICE_CPU)
    if not device:
        fail("Open Image Denoise has no CPU device")
    lib.oidnCommitDevice(device)
    check(device, "device")
    image_filter = lib.oidnNewFilter(device, b"RT")  # the generic ray-tracing filter
    for name in ("color", "albedo", "normal", "output"):
        lib.oidnSetSharedFilterImage(image_filter, name.encode(), ctypes.cast(buffers[name], ctypes.c_void_p),
                                     FORMAT_FLOAT3, width, height, 0, 0, 0)
    lib.oidnSetFilterBool(image_filter, b"hdr", True)  # scene-linear radiance, not [0, 1] colours
    lib.oidnCommitFilter(image_filter)
    check(device, "filter")
    lib.oidnExecuteFilter(image_filter)
    check(device, "denoising")
    with open(os.path.join(folder, "output.f32"), "wb") as f:
        f.write(buffers["output"].raw)
    lib.oidnReleaseFilter(image_filter)
    lib.oidnReleaseDevice(device)


if __name__ == "__main__":
    if len(sys.argv) != 5:
        fail("usage: oidn_worker.py LIBRARY WIDTH HEIGHT DIR")
    main(sys.argv[1:])
