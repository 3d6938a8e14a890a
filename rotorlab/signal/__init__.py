"""rotorlab.signal"""
