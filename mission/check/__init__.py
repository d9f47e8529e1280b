"""`mission check`: what the paper's theory assumes and whether each leader joins its orbit under
the law it flies, verified for one scenario before flight. (The aircraft's own go/no-go before
take-off is ``mission.preflight``.)"""

from mission.check.certify import certify, failed
from mission.check.finding import Finding

__all__ = ["Finding", "certify", "failed"]
