"""Host side of the bilinear sampler (kernels/sampling.py)."""
import numpy as np

from ..core.device import resolve_device, warp


def bilinear_remap(image, map_x, map_y, fill=0.0, device=None):
    """(H_view, W_view, C) float32: ``image`` (H, W, C) float32 sampled bilinearly at (map_x, map_y) (H_view,
    W_view), cv2.remap's convention (pixel centres at integers); ``fill`` where the map is NaN or leaves the
    image."""
    wp = warp()
    from ..kernels.sampling import bilinear_remap_kernel

    device = resolve_device(device)
    out = wp.empty(map_x.shape + (image.shape[2],), dtype=wp.float32, device=device)
    wp.launch(bilinear_remap_kernel, dim=map_x.shape,
              inputs=[wp.array(np.ascontiguousarray(image), dtype=wp.float32, device=device),
                      wp.array(map_x, dtype=wp.float32, device=device),
                      wp.array(map_y, dtype=wp.float32, device=device), float(fill)],
              outputs=[out], device=device)
    return out.numpy()
