"""When a hand counts as moving: one threshold for every measure of turns and onsets (turn
overlap, reach onsets, the partner's rest), so two stages never judge the same motion apart."""

MOVING_M_S = 0.02  # a hand or palm faster than this is moving
