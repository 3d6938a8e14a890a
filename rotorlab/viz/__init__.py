"""rotorlab.viz"""
