"""One record of the world, written in place: cluster labelling and the copies in one call.

A record is what ``swarm.record.Records`` keeps per record interval. Labelling the
clusters and copying the robots' and pucks' state into the record store's row is one
compiled call (``record_world``), instead of a labelling call and a dozen array
copies from Python, which cost 17-20 us a record at the canonical scenario (about 70
robot-steps); the compiled call costs 5-9 us.
"""

import numpy as np
from numba import njit

from swarm.kernels.clusters import label_clusters


@njit(cache=True, _nrt=False)
def record_world(store, k, t, robot_xy, robot_theta, robot_holding, pucks, label_holder,
                 cluster_dist, cgrid, parent, labels, sizes, centroids, floor):
    """Label the clusters and write record ``k`` of ``store`` (``swarm.record.RecordStore``):
    time ``t``, cluster count, largest cluster, pucks held, robot poses and every puck's
    position, level, holder and cluster label. ``label_holder`` is the holder array the
    labelling sees (a puck with a holder >= 0 is in no cluster); parent, labels, sizes,
    centroids and floor are the labelling's buffers. Returns (clusters, pucks held)."""
    n_clusters = label_clusters(pucks.xy, label_holder, cluster_dist, cgrid.start,
                                cgrid.items, cgrid.cell_of, cgrid.fill, cgrid.shape, cgrid.cell,
                                parent, labels, sizes, centroids, floor)
    largest = 0
    for c in range(n_clusters):
        largest = max(largest, np.int64(sizes[c]))
    n_held = 0
    for i in range(robot_holding.shape[0]):
        n_held += robot_holding[i]
        store.robot_xy[k, i, 0] = robot_xy[i, 0]
        store.robot_xy[k, i, 1] = robot_xy[i, 1]
        store.robot_theta[k, i] = robot_theta[i]
        store.robot_holding[k, i] = robot_holding[i]
    for q in range(pucks.xy.shape[0]):
        store.puck_xy[k, q, 0] = pucks.xy[q, 0]
        store.puck_xy[k, q, 1] = pucks.xy[q, 1]
        store.puck_level[k, q] = pucks.level[q]
        store.puck_holder[k, q] = pucks.holder[q]
        store.puck_cluster[k, q] = labels[q]
    store.time_s[k] = t
    store.n_clusters[k] = n_clusters
    store.largest[k] = largest
    store.n_held[k] = n_held
    return n_clusters, n_held
