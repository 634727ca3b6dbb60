"""The paper's chain (``certify --method paper``): the bounds, the conditions (41)-(58), the certificate."""
