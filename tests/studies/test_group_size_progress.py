import numpy as np

from studies.group_size import time_to_fraction


def test_time_to_half_is_the_first_record_with_a_big_enough_cluster():
    ts = {
        "group": np.array(["robots_2"] * 6 + ["robots_3"] * 3),
        "index": np.array([0, 0, 0, 1, 1, 1, 0, 0, 0]),
        "time_s": np.array([0, 60, 120, 0, 60, 120, 0, 60, 120], float),
        "largest": np.array([1, 5, 4, 1, 2, 3, 1, 1, 9], float),
    }
    # 10 pucks: run 0 of robots_2 reaches 5 (= half) at 1 min, then drops; run 1 never does
    t, c = time_to_fraction(ts, "robots_2", 10, 480.0)
    assert t == [1.0, 480.0] and c == [False, True]
    t, c = time_to_fraction(ts, "robots_3", 10, 480.0)
    assert t == [2.0] and c == [False]
