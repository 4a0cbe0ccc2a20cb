"""The region rule's sizes measured at several distances behind the tanker (generated: do not edit).

Written by ``aarwake trust-regions`` (:mod:`aarwake.receiver.trust`, which defines the sizes that
hold) from the study runs listed in RULE['measured']; read by the FMU's single_point_trusted
(:func:`aarwake.runtime.landmarks.trusted_point`). Sizes in receiver spans, x in tanker spans
behind the apex. Plain data: the FMU embeds this module.
"""

RULE = {
 "x_spans": [
  1.0
 ],
 "tip_radius_spans": [
  1.0
 ],
 "kink_radius_spans": [
  0.3
 ],
 "sheet_half_thickness_spans": [
  0.1
 ],
 "span_ratio_limit": 0.3122334455667789,
 "measured": [
  {
   "x_spans": 1.0,
   "study": "docs/accuracy",
   "receiver_span_m": 13.91,
   "span_ratio": 0.3122334455667789,
   "n_positions": 341,
   "n_over_criterion": 115,
   "n_over_outside_nominal": 0,
   "covering_scale": 0.88105205943543,
   "scale": 1.0,
   "sizes_spans": [
    1.0,
    0.3,
    0.1
   ]
  }
 ]
}
