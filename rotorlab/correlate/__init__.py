"""rotorlab.correlate"""
