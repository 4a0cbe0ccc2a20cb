"""The region rule's sizes measured at several distances behind the tanker: :data:`RULE`, read from package data.

The data is ``trust_regions.json`` beside this module (:func:`.trust_rule.read_rule` checks its
format version), written by ``aarwake trust-regions`` (:func:`aarwake.receiver.trust.write_trust_regions`)
from the study runs it lists in 'measured'; read by the FMU's single_point_trusted
(:func:`.trust_rule.untrusted_cause`) and by the native FMU's builder. Sizes in receiver spans, x in
tanker spans behind the apex.
"""

from .trust_rule import RULE_FILE, read_rule

__all__ = ["RULE", "RULE_FILE"]

#: the region rule (the JSON object of :data:`RULE_FILE`)
RULE = read_rule(RULE_FILE)
