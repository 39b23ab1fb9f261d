"""Numerical machinery, independent of what is computed.

The one compile-and-cache path of the C kernels (`build`; their sources are the files of
`flexmodel.numerics.kernels`), compiled batch evaluation of CasADi Functions, the
compiled closed-loop pole kernel, continuation on the torus, scan-and-refine on a path,
clamped modes in batches.

May import: `flexmodel.core`.
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.numerics.batch import (
        BatchedFunction,
        PlaneFunction,
        batched,
        plane_kernel,
        plane_source,
        rows_source,
    )
    from flexmodel.numerics.batched_modes import (
        batch_matrices,
        carry_sign,
        clamped_batch,
        matrices_function,
        signed_reaction,
        spd_inverse,
    )
    from flexmodel.numerics.build import (
        CFLAGS,
        CHECK_CFLAGS,
        SIMD_CFLAGS,
        build_library,
        check_sources,
        compiler_available,
        cpu_id,
        kernel_source,
        no_compiler_reason,
        render,
        require_compiler,
        saved_function,
        warn_fallback,
    )
    from flexmodel.numerics.continuation import (
        BACKWARD_TOL,
        NEWTON_TOL,
        STEP_FLOOR,
        CurveSystem,
        backward_error,
        curve_tangent,
        densify,
        project,
        trace_curve,
        trace_curve_partial,
        wrap,
    )
    from flexmodel.numerics.pole_kernel import (
        MODES_CFLAGS,
        ModesKernel,
        modes_kernel,
        pole_kernel_source,
    )
    from flexmodel.numerics.scan_refine import (
        PathRoot,
        path_solver,
        roots_on_path,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "BatchedFunction",
    "PlaneFunction",
    "batched",
    "plane_kernel",
    "rows_source",
    "plane_source",
    "build_library",
    "compiler_available",
    "require_compiler",
    "no_compiler_reason",
    "cpu_id",
    "kernel_source",
    "render",
    "warn_fallback",
    "saved_function",
    "check_sources",
    "CFLAGS",
    "SIMD_CFLAGS",
    "CHECK_CFLAGS",
    "ModesKernel",
    "modes_kernel",
    "pole_kernel_source",
    "MODES_CFLAGS",
    "NEWTON_TOL",
    "BACKWARD_TOL",
    "backward_error",
    "wrap",
    "CurveSystem",
    "trace_curve",
    "trace_curve_partial",
    "STEP_FLOOR",
    "project",
    "curve_tangent",
    "densify",
    "PathRoot",
    "path_solver",
    "roots_on_path",
    "matrices_function",
    "batch_matrices",
    "clamped_batch",
    "carry_sign",
    "signed_reaction",
    "spd_inverse",
]
