"""The region rule's sizes measured at several distances behind the tanker (generated: do not edit).

Written by ``aarwake trust-regions`` (:mod:`aarwake.receiver.trust`, which defines the sizes that
hold) from the study runs listed in RULE['measured']; read by the FMU's single_point_trusted
(:func:`aarwake.runtime.landmarks.untrusted_reason`). Sizes in receiver spans, x in tanker spans
behind the apex. Plain data: the FMU embeds this module.
"""

RULE = {
 "x_spans": [
  0.5,
  1.0,
  2.0,
  3.0
 ],
 "tip_radius_spans": [
  1.0,
  1.0,
  1.0,
  1.3
 ],
 "kink_radius_spans": [
  0.3,
  0.3,
  0.336,
  0.375
 ],
 "sheet_half_thickness_spans": [
  0.1,
  0.1,
  0.11499999999999999,
  0.1
 ],
 "span_ratio_limit": 0.3122334455667789,
 "measured": [
  {
   "x_spans": 0.5,
   "study": "docs/accuracy/x_spans_0.5",
   "receiver_span_m": 13.91,
   "span_ratio": 0.3122334455667789,
   "n_positions": 341,
   "n_over_criterion": 111,
   "over_outside_nominal": [],
   "factors": [
    1.0,
    1.0,
    1.0
   ],
   "sizes_spans": [
    1.0,
    0.3,
    0.1
   ]
  },
  {
   "x_spans": 1.0,
   "study": "docs/accuracy",
   "receiver_span_m": 13.91,
   "span_ratio": 0.3122334455667789,
   "n_positions": 341,
   "n_over_criterion": 115,
   "over_outside_nominal": [],
   "factors": [
    1.0,
    1.0,
    1.0
   ],
   "sizes_spans": [
    1.0,
    0.3,
    0.1
   ]
  },
  {
   "x_spans": 2.0,
   "study": "docs/accuracy/x_spans_2",
   "receiver_span_m": 13.91,
   "span_ratio": 0.3122334455667789,
   "n_positions": 341,
   "n_over_criterion": 120,
   "over_outside_nominal": [
    {
     "y_m": 2.2275,
     "z_m": 2.0,
     "dCl_sp": 0.001462835095,
     "ratios": [
      1.3816,
      1.2378,
      1.1447
     ],
     "enlarges": "sheet"
    },
    {
     "y_m": 4.455,
     "z_m": 6.0,
     "dCl_sp": -0.001238768742,
     "ratios": [
      1.2994,
      1.1141,
      1.9309
     ],
     "enlarges": "kink"
    }
   ],
   "factors": [
    1.0,
    1.12,
    1.15
   ],
   "sizes_spans": [
    1.0,
    0.336,
    0.11499999999999999
   ]
  },
  {
   "x_spans": 3.0,
   "study": "docs/accuracy/x_spans_3",
   "receiver_span_m": 13.91,
   "span_ratio": 0.3122334455667789,
   "n_positions": 341,
   "n_over_criterion": 130,
   "over_outside_nominal": [
    {
     "y_m": 2.2275,
     "z_m": 2.0,
     "dCl_sp": 0.001087168497,
     "ratios": [
      1.3301,
      1.2459,
      2.2045
     ],
     "enlarges": "kink"
    },
    {
     "y_m": 4.455,
     "z_m": 8.0,
     "dCl_sp": -0.001240310452,
     "ratios": [
      1.2971,
      1.3057,
      2.3263
     ],
     "enlarges": "tip"
    },
    {
     "y_m": 5.56875,
     "z_m": 8.0,
     "dCl_sp": -0.001198384921,
     "ratios": [
      1.2259,
      1.1908,
      2.5147
     ],
     "enlarges": "kink"
    }
   ],
   "factors": [
    1.3,
    1.25,
    1.0
   ],
   "sizes_spans": [
    1.3,
    0.375,
    0.1
   ]
  }
 ]
}
