"""The one import shim of the compiled C kernel: everything else imports here."""
from halftone._halftone_kernel import ffi, lib

__all__ = ["ffi", "lib"]
