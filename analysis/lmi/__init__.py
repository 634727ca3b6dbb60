"""The sound certificate for sets of true plants (``certify --method lmi``)."""
